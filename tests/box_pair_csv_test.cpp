// Box pair CSV: the three layouts and the exact text of every bad-input message.
#include <gtest/gtest.h>

#include "geometry/box_pair_csv.h"
#include "src/common/error.h"

namespace aos::geometry {
namespace {

const char* kYawHeader = "ax,ay,az,asx,asy,asz,ayaw,bx,by,bz,bsx,bsy,bsz,byaw\n";
const char* kQuatHeader =
    "ax,ay,az,asx,asy,asz,aqw,aqx,aqy,aqz,bx,by,bz,bsx,bsy,bsz,bqw,bqx,bqy,bqz\n";

std::string error_of(const std::string& text, BoxCsvFormat format = BoxCsvFormat::kBoxes) {
  try {
    parse_box_pairs_csv(text, "pairs.csv", format);
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

std::string corner_row(const OrientedBox& a, const OrientedBox& b) {
  std::string row;
  for (const OrientedBox* box : {&a, &b}) {
    for (const auto& c : box->corners()) {
      for (int i = 0; i < 3; ++i) row += (row.empty() ? "" : ",") + std::to_string(c[i]);
    }
  }
  return row + "\n";
}

std::string corner_header() {
  std::string h;
  for (const char box : {'a', 'b'})
    for (int k = 0; k < 8; ++k)
      for (const char axis : {'x', 'y', 'z'}) {
        h += (h.empty() ? "" : ",") + std::string(1, box) + std::to_string(k) + axis;
      }
  return h + "\n";
}

TEST(BoxPairCsv, ReadsAllThreeLayouts) {
  const BoxPairTable yaw = parse_box_pairs_csv(
      std::string(kYawHeader) + "0,0,0,1,1,1,0, 0.5,0,0,1,1,1,0\n\n1,2,3,1,2,3,0.5,1,2,3,1,2,3,0.5\r\n",
      "pairs.csv", BoxCsvFormat::kBoxes);
  ASSERT_EQ(yaw.layout, BoxCsvLayout::kYaw);
  ASSERT_EQ(yaw.rows.size(), 2u);
  EXPECT_EQ(yaw.rows[0].line, 2);
  EXPECT_EQ(yaw.rows[1].line, 4);
  EXPECT_DOUBLE_EQ(box_iou_exact(yaw.rows[0].a, yaw.rows[0].b).iou, 1.0 / 3.0);

  const BoxPairTable quat = parse_box_pairs_csv(
      std::string(kQuatHeader) + "0,0,0,1,1,1,2,0,0,0,0,0,0,1,1,1,0.7071,0,0.7071,0\n",
      "pairs.csv", BoxCsvFormat::kBoxes);
  ASSERT_EQ(quat.layout, BoxCsvLayout::kQuaternion);
  EXPECT_NEAR(box_iou_exact(quat.rows[0].a, quat.rows[0].b).iou, 1.0, 1e-12);  // 90 deg about y

  const OrientedBox a = box_from_yaw({0.5, 0.5, 0.5}, {1, 1, 1}, 0);
  const OrientedBox b = box_from_yaw({1.0, 1.0, 0.5}, {1, 1, 1}, 0);
  const BoxPairTable corners =
      parse_box_pairs_csv(corner_header() + corner_row(a, b), "pairs.csv", BoxCsvFormat::kCorners);
  ASSERT_EQ(corners.layout, BoxCsvLayout::kCorners);
  EXPECT_NEAR(box_iou_exact(corners.rows[0].a, corners.rows[0].b).iou, 1.0 / 7.0, 1e-12);
}

TEST(BoxPairCsv, BadInputMessages) {
  const std::string h = kYawHeader;
  EXPECT_EQ(error_of(""), "pairs.csv:1: empty file, expected a header line");
  EXPECT_EQ(error_of("a,b,c\n"),
            "pairs.csv:1: header must be 'ax,ay,az,asx,asy,asz,ayaw,bx,by,bz,bsx,bsy,bsz,byaw' or "
            "'ax,ay,az,asx,asy,asz,aqw,aqx,aqy,aqz,bx,by,bz,bsx,bsy,bsz,bqw,bqx,bqy,bqz'");
  EXPECT_EQ(error_of(h + "0,0,0,1,1,1,0\n"), "pairs.csv:2: expected 14 columns, got 7");
  EXPECT_EQ(error_of(h + "0,0,0,1,1,1,0,0,0,0,1,1e44,1,0\n"),
            "pairs.csv:2: columns bx..byaw: size.y must be within +-1e+09 m, got 1e+44");
  EXPECT_EQ(error_of(h + "0,0,0,1,abc,1,0,0,0,0,1,1,1,0\n"),
            "pairs.csv:2: column asy: not a number: 'abc'");
  EXPECT_EQ(error_of(h + "0,0,0,1,1,1,0,0,0,0,1,1,1,\n"), "pairs.csv:2: column byaw: not a number: ''");
  EXPECT_EQ(error_of(h + "0,0,0,1,1,1,nan,0,0,0,1,1,1,0\n"),
            "pairs.csv:2: column ayaw: must be finite, got nan");
  EXPECT_EQ(error_of(h + "0,0,0,1,1,1,0,0,0,0,0,1,1,0\n"),
            "pairs.csv:2: column bsx: must be > 0, got 0");
  EXPECT_EQ(error_of(h + "0,0,0,1,1,1,0,0,0,0,1,-2.5,1,0\n"),
            "pairs.csv:2: column bsy: must be > 0, got -2.5");
  EXPECT_EQ(error_of(h + "0,0,0,1,1,1,0,0,0,0,1,1,1,1e999\n"),
            "pairs.csv:2: column byaw: out of double range: '1e999'");
  EXPECT_EQ(error_of(std::string(kQuatHeader) + "0,0,0,1,1,1,0,0,0,0,0,0,0,1,1,1,1,0,0,0\n"),
            "pairs.csv:2: columns aqw,aqx,aqy,aqz: quaternion must be non-zero, got (0, 0, 0, 0)");
  EXPECT_EQ(error_of(kYawHeader, BoxCsvFormat::kCorners).rfind("pairs.csv:1: header must be 'a0x,a0y,a0z,a1x,", 0), 0u);
  // Corners of a sheared box.
  const OrientedBox cube = box_from_yaw({0, 0, 0}, {1, 1, 1}, 0);
  std::string row = corner_row(cube, cube);
  row.replace(0, row.find(','), "0.3");  // move corner 0 of a by 0.3 in x
  EXPECT_EQ(error_of(corner_header() + row, BoxCsvFormat::kCorners)
                .rfind("pairs.csv:2: columns a0x..a7z: corners do not form a rectangular box: corner 0 is ", 0),
            0u);
}

TEST(BoxSpec, ParsesYawAndQuaternionAndNamesTheFlag) {
  EXPECT_DOUBLE_EQ(parse_box_spec("1,2,3,4,5,6,0.5", "--a").size.z(), 6.0);
  EXPECT_NEAR(parse_box_spec("0,0,0,1,1,1,0,0,0,1", "--b").rotation(0, 0), -1.0, 1e-15);
  try {
    parse_box_spec("1,2,3", "--a");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "--a: expected 7 values (cx,cy,cz,sx,sy,sz,yaw) or 10 (cx,cy,cz,sx,sy,sz,qw,qx,qy,qz), got 3");
  }
  try {
    parse_box_spec("0,0,0,1,1,x,0", "--b");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--b: sz: not a number: 'x'");
  }
}

TEST(BoxPairCsv, OutputHas17SignificantDigits) {
  EXPECT_EQ(format_iou_csv({IouResult{1.0 / 3.0, 0.5, 1.5}}),
            "iou,inter_volume,union_volume\n0.33333333333333331,0.5,1.5\n");
}

}  // namespace
}  // namespace aos::geometry
