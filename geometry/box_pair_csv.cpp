#include "geometry/box_pair_csv.h"

#include <array>
#include <charconv>
#include <cmath>

#include "src/common/error.h"
#include "src/common/text_file.h"

namespace aos::geometry {

namespace {

std::vector<std::string> header_names(BoxCsvLayout layout) {
  std::vector<std::string> names;
  for (const char box : {'a', 'b'}) {
    const std::string p(1, box);
    if (layout == BoxCsvLayout::kCorners) {
      for (int k = 0; k < 8; ++k) {
        for (const char axis : {'x', 'y', 'z'}) names.push_back(p + std::to_string(k) + axis);
      }
      continue;
    }
    for (const char* field : {"x", "y", "z", "sx", "sy", "sz"}) names.push_back(p + field);
    if (layout == BoxCsvLayout::kYaw) {
      names.push_back(p + "yaw");
    } else {
      for (const char* field : {"qw", "qx", "qy", "qz"}) names.push_back(p + field);
    }
  }
  return names;
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) out += (i ? "," : "") + names[i];
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

// Parses a number; `where` prefixes the message ("FILE:LINE: column NAME").
double parse_number(std::string_view text, const std::string& where) {
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto result = std::from_chars(text.data(), end, value);
  if (text.empty() || result.ec == std::errc::invalid_argument || result.ptr != end) {
    throw InputError(where + ": not a number: '" + std::string(text) + "'");
  }
  if (result.ec == std::errc::result_out_of_range) {
    throw InputError(where + ": out of double range: '" + std::string(text) + "'");
  }
  return value;
}

// Builds a box from parsed values laid out as `layout` starting at `offset`; messages
// name the column.
OrientedBox make_box(const std::vector<double>& v, size_t offset, BoxCsvLayout layout,
                     const std::vector<std::string>& names, const std::string& where) {
  auto column = [&](size_t i) { return where + ": column " + names[offset + i]; };
  if (layout == BoxCsvLayout::kCorners) {
    std::array<Eigen::Vector3d, 8> corners;
    for (size_t i = 0; i < 24; ++i) {
      if (!std::isfinite(v[offset + i])) {
        throw InputError(column(i) + ": must be finite, got " + format_short(v[offset + i]));
      }
      corners[i / 3][static_cast<int>(i % 3)] = v[offset + i];
    }
    try {
      return box_from_corners(corners);
    } catch (const InputError& e) {
      throw InputError(where + ": columns " + names[offset] + ".." + names[offset + 23] + ": " +
                       e.what());
    }
  }
  const size_t count = layout == BoxCsvLayout::kYaw ? 7 : 10;
  for (size_t i = 0; i < count; ++i) {
    if (!std::isfinite(v[offset + i])) {
      throw InputError(column(i) + ": must be finite, got " + format_short(v[offset + i]));
    }
  }
  for (size_t i = 3; i < 6; ++i) {
    if (!(v[offset + i] > 0.0)) {
      throw InputError(column(i) + ": must be > 0, got " + format_short(v[offset + i]));
    }
  }
  const Eigen::Vector3d center(v[offset], v[offset + 1], v[offset + 2]);
  const Eigen::Vector3d size(v[offset + 3], v[offset + 4], v[offset + 5]);
  if (layout == BoxCsvLayout::kYaw) {
    try {
      return box_from_yaw(center, size, v[offset + 6]);
    } catch (const InputError& e) {  // beyond kMaxBoxCoordinate
      throw InputError(where + ": columns " + names[offset] + ".." + names[offset + 6] + ": " + e.what());
    }
  }
  try {
    return box_from_quaternion(center, size,
                               {v[offset + 6], v[offset + 7], v[offset + 8], v[offset + 9]});
  } catch (const InputError& e) {
    throw InputError(where + ": columns " + names[offset + 6] + "," + names[offset + 7] + "," +
                     names[offset + 8] + "," + names[offset + 9] + ": " + e.what());
  }
}

}  // namespace

BoxPairTable parse_box_pairs_csv(std::string_view text, const std::string& source,
                                 BoxCsvFormat format) {
  BoxPairTable table;
  std::vector<std::string> names;
  bool have_header = false;
  int line_number = 0;
  std::vector<double> values;
  while (!text.empty()) {
    const size_t newline = text.find('\n');
    const std::string_view line = trim(text.substr(0, newline));
    text = newline == std::string_view::npos ? std::string_view() : text.substr(newline + 1);
    ++line_number;
    if (line.empty()) continue;
    const std::string where = source + ":" + std::to_string(line_number);
    const std::vector<std::string_view> fields = split(line);
    if (!have_header) {
      std::vector<std::string> header(fields.begin(), fields.end());
      const std::vector<BoxCsvLayout> allowed =
          format == BoxCsvFormat::kCorners
              ? std::vector<BoxCsvLayout>{BoxCsvLayout::kCorners}
              : std::vector<BoxCsvLayout>{BoxCsvLayout::kYaw, BoxCsvLayout::kQuaternion};
      for (const BoxCsvLayout layout : allowed) {
        if (header == header_names(layout)) {
          table.layout = layout;
          names = header_names(layout);
          have_header = true;
        }
      }
      if (!have_header) {
        // Built with append: GCC 12 warns falsely (-Wrestrict) on "'" + std::string.
        std::string expected;
        for (size_t i = 0; i < allowed.size(); ++i) {
          expected.append(i == 0 ? "'" : " or '").append(join(header_names(allowed[i]))).append("'");
        }
        throw InputError(where + ": header must be " + expected);
      }
      continue;
    }
    if (fields.size() != names.size()) {
      throw InputError(where + ": expected " + std::to_string(names.size()) + " columns, got " +
                       std::to_string(fields.size()));
    }
    values.resize(fields.size());
    for (size_t i = 0; i < fields.size(); ++i) {
      values[i] = parse_number(fields[i], where + ": column " + names[i]);
    }
    BoxPairRow row;
    row.line = line_number;
    row.a = make_box(values, 0, table.layout, names, where);
    row.b = make_box(values, names.size() / 2, table.layout, names, where);
    table.rows.push_back(row);
  }
  if (!have_header) throw InputError(source + ":1: empty file, expected a header line");
  return table;
}

BoxPairTable read_box_pairs_csv(const std::filesystem::path& path, BoxCsvFormat format) {
  return parse_box_pairs_csv(read_text_file(path), path.string(), format);
}

OrientedBox parse_box_spec(std::string_view spec, const std::string& flag) {
  const std::vector<std::string_view> fields = split(spec);
  if (fields.size() != 7 && fields.size() != 10) {
    throw InputError(flag + ": expected 7 values (cx,cy,cz,sx,sy,sz,yaw) or 10 "
                            "(cx,cy,cz,sx,sy,sz,qw,qx,qy,qz), got " +
                     std::to_string(fields.size()));
  }
  static const char* kNames[10] = {"cx", "cy", "cz", "sx", "sy", "sz", "yaw", "qx", "qy", "qz"};
  std::vector<double> v;
  for (size_t i = 0; i < fields.size(); ++i) {
    const std::string name = fields.size() == 10 && i == 6 ? "qw" : kNames[i];
    v.push_back(parse_number(fields[i], flag + ": " + name));
  }
  try {
    const Eigen::Vector3d center(v[0], v[1], v[2]), size(v[3], v[4], v[5]);
    if (v.size() == 7) return box_from_yaw(center, size, v[6]);
    return box_from_quaternion(center, size, {v[6], v[7], v[8], v[9]});
  } catch (const InputError& e) {
    throw InputError(flag + ": " + e.what());
  }
}

std::string format_iou_csv(const std::vector<IouResult>& results) {
  std::string out = "iou,inter_volume,union_volume\n";
  out.reserve(out.size() + results.size() * 64);
  for (const IouResult& r : results) {
    out += format_double(r.iou) + "," + format_double(r.intersection_volume) + "," +
           format_double(r.union_volume) + "\n";
  }
  return out;
}

}  // namespace aos::geometry
