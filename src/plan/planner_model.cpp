#include "src/plan/planner_model.h"

#include <bit>
#include <cmath>
#include <cstring>

#include "src/benchmark/benchmark_config.h"
#include "src/common/atomic_file.h"
#include "src/common/error.h"
#include "src/common/fnv1a.h"
#include "src/common/text_file.h"
#include "src/plan/image_observation.h"
#include "src/plan/planner_encoder.h"

namespace aos::plan {

static_assert(std::endian::native == std::endian::little, "the planner files are little-endian");

const std::vector<float>& FloatArrayFile::array(const std::string& name, const std::string& source) const {
  for (const auto& [n, values] : arrays) {
    if (n == name) return values;
  }
  throw InputError(source + ": no array '" + name + "'");
}

std::vector<float> pack_bytes(std::string_view bytes) {
  std::vector<float> out((bytes.size() + 2) / 3, 0.0f);
  for (size_t i = 0; i < bytes.size(); ++i) {
    out[i / 3] += static_cast<float>(static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i])) << (8 * (i % 3)));
  }
  return out;
}

std::vector<std::uint8_t> unpack_bytes(const std::vector<float>& packed, size_t count, const std::string& source,
                                       const std::string& name) {
  if (packed.size() != (count + 2) / 3) {
    throw InputError(source + ": array '" + name + "': " + std::to_string(packed.size()) + " values for " +
                     std::to_string(count) + " bytes");
  }
  std::vector<std::uint8_t> out(count);
  for (size_t k = 0; k < packed.size(); ++k) {
    const float v = packed[k];
    if (!(v >= 0.0f && v < 16777216.0f) || v != std::floor(v)) {
      throw InputError(source + ": array '" + name + "': value " + std::to_string(k) + " is not three packed bytes");
    }
    const auto word = static_cast<std::uint32_t>(v);
    for (size_t j = 0; j < 3 && 3 * k + j < count; ++j) out[3 * k + j] = static_cast<std::uint8_t>(word >> (8 * j));
  }
  return out;
}

FloatArraySource float_array_view(std::string name, std::span<const float> values) {
  return {std::move(name), values.size(), [values](const FloatArraySource::Put& put) { put(values); }};
}

void write_float_array_file(const std::filesystem::path& path, const std::string& magic, const nlohmann::json& header,
                            const std::vector<FloatArraySource>& arrays) {
  AOS_DEMAND(magic.size() == 8);
  nlohmann::json full = header;
  full["arrays"] = nlohmann::json::array();
  for (const FloatArraySource& a : arrays) full["arrays"].push_back({{"name", a.name}, {"count", a.count}});
  const std::string text = full.dump();
  AtomicFileWriter writer(path);
  Fnv1a64 checksum;
  auto put = [&](const void* data, size_t size) {
    checksum.bytes(data, size);
    writer.write(data, size);
  };
  const std::uint64_t length = text.size();
  put(magic.data(), magic.size());
  put(&length, sizeof length);
  put(text.data(), text.size());
  for (const FloatArraySource& a : arrays) {
    size_t written = 0;
    a.values([&](std::span<const float> piece) {
      put(piece.data(), piece.size_bytes());
      written += piece.size();
    });
    AOS_DEMAND(written == a.count);
  }
  const std::uint64_t digest = checksum.digest();
  writer.write(&digest, sizeof digest);
  writer.commit();
}

void write_float_array_file(const std::filesystem::path& path, const std::string& magic, const FloatArrayFile& f) {
  std::vector<FloatArraySource> arrays;
  arrays.reserve(f.arrays.size());
  for (const auto& [name, values] : f.arrays) arrays.push_back(float_array_view(name, values));
  write_float_array_file(path, magic, f.header, arrays);
}

std::string_view float_array_file_kind(std::string_view magic) {
  // Every policy's model and checkpoint files, so that loading one as another names both.
  static constexpr std::pair<std::string_view, std::string_view> kKinds[] = {
      {"AOSPLNR1", "planner model"},
      {"AOSPCKP1", "planner checkpoint"},
      {"AOSNBV01", "DNN-RL next-best-view model"},
      {"AOSDQN01", "DQN model"},
      {"AOSDQCK1", "DQN checkpoint"},
      {"AOSNBL01", "DNN-RL label file"},
      {"AOSCMP01", "CMP model"},
      {"AOSCMCK1", "CMP A2C checkpoint"},
  };
  for (const auto& [m, kind] : kKinds) {
    if (m == magic) return kind;
  }
  return {};
}

void HeaderFields::fail(const std::string& field, const std::string& problem) const {
  throw InputError(source_ + ": field '" + field + "': " + problem);
}

long long HeaderFields::integer(const std::string& field, long long lo, long long hi) const {
  if (!h_.contains(field) || !h_[field].is_number_integer()) fail(field, "missing or not an integer");
  const long long v = h_[field].get<long long>();
  if (v < lo || v > hi) fail(field, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + std::to_string(v));
  return v;
}

double HeaderFields::number(const std::string& field, double lo, double hi) const {
  if (!h_.contains(field) || !h_[field].is_number()) fail(field, "missing or not a number");
  const double v = h_[field].get<double>();
  if (!(v >= lo && v <= hi)) fail(field, "must be in [" + format_short(lo) + ", " + format_short(hi) + "], got " + format_short(v));
  return v;
}

std::string HeaderFields::text(const std::string& field) const {
  if (!h_.contains(field) || !h_[field].is_string()) fail(field, "missing or not a string");
  return h_[field].get<std::string>();
}

std::vector<float> checked_parameters(const FloatArrayFile& f, const std::string& source, int count) {
  std::vector<float> p = f.array("parameters", source);
  if (static_cast<int>(p.size()) != count) {
    throw InputError(source + ": array 'parameters': " + std::to_string(p.size()) + " values, the network's shape needs " +
                     std::to_string(count));
  }
  for (const float v : p) {
    if (!std::isfinite(v)) throw InputError(source + ": array 'parameters' holds a non-finite value");
  }
  return p;
}

FloatArrayFile read_float_array_file(const std::filesystem::path& path, const std::string& magic) {
  return parse_float_array_file(read_text_file(path), path.string(), magic);
}

FloatArrayFile parse_float_array_file(std::string_view bytes, const std::string& source, const std::string& magic) {
  auto fail = [&](const std::string& problem) -> void { throw InputError(source + ": " + problem); };
  if (bytes.size() < 8 + 8 + 8) fail("too short to be a planner file (" + std::to_string(bytes.size()) + " bytes)");
  if (bytes.compare(0, 8, magic) != 0) {
    const std::string_view found = float_array_file_kind(bytes.substr(0, 8));
    fail("not a " + std::string(float_array_file_kind(magic)) +
         (found.empty() ? " (it does not start with '" + magic + "')"
                        : ": it is a " + std::string(found) + " ('" + std::string(bytes.substr(0, 8)) + "', not '" +
                              magic + "')"));
  }
  std::uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  if (fnv1a_64(bytes.substr(0, bytes.size() - 8)) != stored) fail("checksum mismatch: the file is truncated or corrupted");
  std::uint64_t header_length = 0;
  std::memcpy(&header_length, bytes.data() + 8, 8);
  if (header_length > bytes.size() - 24) fail("header length " + std::to_string(header_length) + " exceeds the file");
  FloatArrayFile f;
  try {
    f.header = nlohmann::json::parse(bytes.substr(16, header_length));
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("header is not valid JSON: ") + e.what());
  }
  if (!f.header.is_object() || !f.header.contains("arrays") || !f.header["arrays"].is_array()) {
    fail("header has no 'arrays' list");
  }
  size_t offset = 16 + header_length;
  const size_t end = bytes.size() - 8;
  for (const auto& a : f.header["arrays"]) {
    if (!a.is_object() || !a.contains("name") || !a["name"].is_string() || !a.contains("count") ||
        !a["count"].is_number_unsigned()) {
      fail("header 'arrays': each entry needs a string 'name' and an unsigned 'count'");
    }
    const std::uint64_t count = a["count"].get<std::uint64_t>();
    if (count > (end - offset) / sizeof(float)) fail("array '" + a["name"].get<std::string>() + "' exceeds the file");
    std::vector<float> values(count);
    if (count > 0) std::memcpy(values.data(), bytes.data() + offset, count * sizeof(float));
    offset += count * sizeof(float);
    for (const float v : values) {
      if (!std::isfinite(v)) fail("array '" + a["name"].get<std::string>() + "' holds a non-finite value");
    }
    f.arrays.emplace_back(a["name"].get<std::string>(), std::move(values));
  }
  if (offset != end) fail(std::to_string(end - offset) + " bytes after the last array");
  f.header.erase("arrays");
  return f;
}

nlohmann::json PlannerModel::header() const {
  // The oldest format that holds the model: the fixed-feature planners' files are as before.
  nlohmann::json h = {{"format_version", shape.image_channels > 0 ? kPlannerModelFormat : 1},
          {"encoder_version", encoder_version},
          {"network",
           {{"features", shape.features}, {"visual", shape.visual}, {"word", shape.word}, {"targets", shape.targets},
            {"hidden", shape.hidden}, {"time", shape.time}, {"max_steps", shape.max_steps}, {"actions", shape.actions}}},
          {"stop_action", stop_action},
          {"config_hash", config_hash},
          {"detector_model_hash", detector_model_hash},
          {"stage", stage},
          {"env_steps", env_steps},
          {"updates", updates},
          {"pretrain_steps", pretrain_steps}};
  if (shape.image_channels > 0) h["network"]["image_channels"] = shape.image_channels;
  // Only TD-RL's files carry these, so that the other planners' bytes are as before.
  if (shape.target_images) {
    h["network"]["target_images"] = true;
    h["target_images"] = nlohmann::json::array();
    for (const TargetImage& t : target_images) {
      h["target_images"].push_back({{"category", std::string(sim::category_name(t.category))}, {"room", t.room}, {"sample", t.sample}});
    }
  }
  return h;
}

PlannerModel PlannerModel::from_header(const nlohmann::json& h, const std::string& source) {
  auto fail = [&](const std::string& field, const std::string& problem) {
    throw InputError(source + ": field '" + field + "': " + problem);
  };
  auto integer = [&](const nlohmann::json& obj, const std::string& field, const std::string& path, long long lo,
                     long long hi) -> long long {
    if (!obj.contains(field) || !obj[field].is_number_integer()) fail(path, "missing or not an integer");
    const long long v = obj[field].get<long long>();
    if (v < lo || v > hi) fail(path, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + std::to_string(v));
    return v;
  };
  auto text = [&](const std::string& field) -> std::string {
    if (!h.contains(field) || !h[field].is_string()) fail(field, "missing or not a string");
    return h[field].get<std::string>();
  };
  PlannerModel m;
  const long long version = integer(h, "format_version", "format_version", 0, 1000000);
  if (version < 1 || version > kPlannerModelFormat) {
    fail("format_version", "this build reads versions 1 to " + std::to_string(kPlannerModelFormat) + ", got " +
                               std::to_string(version));
  }
  m.encoder_version = static_cast<int>(integer(h, "encoder_version", "encoder_version", 0, 1000000));
  if (m.encoder_version < 1 || m.encoder_version > kLatestEncoderVersion) {
    fail("encoder_version", "this build's observation features are versions 1 to " +
                                std::to_string(kLatestEncoderVersion) + ", got " + std::to_string(m.encoder_version));
  }
  if (!h.contains("network") || !h["network"].is_object()) fail("network", "missing or not an object");
  const nlohmann::json& n = h["network"];
  auto dim = [&](const char* f, long long hi) { return static_cast<int>(integer(n, f, std::string("network.") + f, 1, hi)); };
  m.shape.features = dim("features", 100000);
  m.shape.visual = dim("visual", 4096);
  m.shape.word = dim("word", 4096);
  m.shape.targets = dim("targets", 4096);
  m.shape.hidden = dim("hidden", 4096);
  m.shape.time = dim("time", 4096);
  m.shape.max_steps = dim("max_steps", 10000);
  m.shape.actions = dim("actions", 9);
  if (m.shape.features != encoder_feature_count(m.encoder_version)) {
    fail("network.features", "must be " + std::to_string(encoder_feature_count(m.encoder_version)) +
                                 " for encoder version " + std::to_string(m.encoder_version) + ", got " +
                                 std::to_string(m.shape.features));
  }
  if (n.contains("image_channels")) {
    if (version < 2) fail("network.image_channels", "needs format version 2, the file is version 1");
    m.shape.image_channels = static_cast<int>(integer(n, "image_channels", "network.image_channels", 3, 4));
  }
  if (m.shape.image_channels != image_encoder_channels(m.encoder_version)) {
    fail("network.image_channels", "must be " + std::to_string(image_encoder_channels(m.encoder_version)) +
                                       " for encoder version " + std::to_string(m.encoder_version) + ", got " +
                                       std::to_string(m.shape.image_channels));
  }
  if (n.contains("target_images")) {
    if (!n["target_images"].is_boolean()) fail("network.target_images", "not a boolean");
    m.shape.target_images = n["target_images"].get<bool>();
  }
  if (m.shape.target_images) {
    if (m.encoder_version != kTargetFreeEncoderVersion && !is_image_encoder(m.encoder_version)) {
      fail("encoder_version", "target images need the target-free encoder version " +
                                  std::to_string(kTargetFreeEncoderVersion) + " or an image encoder (5, 6), got " +
                                  std::to_string(m.encoder_version));
    }
    if (m.shape.word != m.shape.visual) fail("network.word", "must equal network.visual with target images");
    if (!h.contains("target_images") || !h["target_images"].is_array()) fail("target_images", "missing or not a list");
    for (const auto& t : h["target_images"]) {
      if (!t.is_object() || !t.contains("category") || !t["category"].is_string() || !t.contains("room") ||
          !t["room"].is_number_integer() || !t.contains("sample") || !t["sample"].is_string()) {
        fail("target_images", "each entry needs a string 'category', an integer 'room' and a string 'sample'");
      }
      const auto category = sim::target_category(t["category"].get<std::string>());
      if (!category) fail("target_images", "unknown category '" + t["category"].get<std::string>() + "'");
      m.target_images.push_back({*category, t["room"].get<int>(), t["sample"].get<std::string>()});
    }
    if (static_cast<int>(m.target_images.size()) != m.shape.targets) {
      fail("target_images", std::to_string(m.target_images.size()) + " entries, network.targets is " +
                                std::to_string(m.shape.targets));
    }
    for (const sim::Category c : sim::target_categories()) {
      bool any = false;
      for (const TargetImage& t : m.target_images) any = any || t.category == c;
      if (!any) fail("target_images", "none of category " + std::string(sim::category_name(c)));
    }
  } else if (m.shape.targets != 6) {
    fail("network.targets", "must be 6, got " + std::to_string(m.shape.targets));
  }
  if (m.shape.actions != 8 && m.shape.actions != 9) fail("network.actions", "must be 8 or 9, got " + std::to_string(m.shape.actions));
  if (!h.contains("stop_action") || !h["stop_action"].is_boolean()) fail("stop_action", "missing or not a boolean");
  m.stop_action = h["stop_action"].get<bool>();
  if (m.stop_action != (m.shape.actions == 9)) fail("stop_action", "disagrees with network.actions");
  m.config_hash = text("config_hash");
  m.detector_model_hash = text("detector_model_hash");
  m.stage = text("stage");
  m.env_steps = integer(h, "env_steps", "env_steps", 0, 1LL << 62);
  m.updates = integer(h, "updates", "updates", 0, 1LL << 62);
  m.pretrain_steps = integer(h, "pretrain_steps", "pretrain_steps", 0, 1LL << 62);
  return m;
}

void save_planner_model(const std::filesystem::path& path, const PlannerModel& model) {
  FloatArrayFile f;
  f.header = model.header();
  f.arrays.emplace_back("parameters", model.parameters);
  write_float_array_file(path, "AOSPLNR1", f);
}

PlannerModel planner_model_from(const FloatArrayFile& f, const nlohmann::json& header, const std::string& source) {
  PlannerModel m = PlannerModel::from_header(header, source);
  m.parameters = f.array("parameters", source);
  const int needed = planner_parameter_count(m.shape);
  if (static_cast<int>(m.parameters.size()) != needed) {
    throw InputError(source + ": array 'parameters': " + std::to_string(m.parameters.size()) +
                     " values, the network's shape needs " + std::to_string(needed));
  }
  return m;
}

PlannerModel load_planner_model(const std::filesystem::path& path) {
  return parse_planner_model(read_text_file(path), path.string());
}

PlannerModel parse_planner_model(std::string_view bytes, const std::string& source) {
  const FloatArrayFile f = parse_float_array_file(bytes, source, "AOSPLNR1");
  return planner_model_from(f, f.header, source);
}

std::string file_hash(const std::filesystem::path& path) { return benchmark::hash_hex(read_text_file(path)); }

}  // namespace aos::plan
