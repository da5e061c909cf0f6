#pragma once
// Reading box pairs for `aos_iou` (docs/formats.md, "Box pair CSV").
//
// Three layouts, told apart by the header line:
//   yaw:        ax,ay,az,asx,asy,asz,ayaw,bx,by,bz,bsx,bsy,bsz,byaw          (yaw in radians)
//   quaternion: ax,ay,az,asx,asy,asz,aqw,aqx,aqy,aqz,bx,...,bqz             (Hamilton, active)
//   corners:    a0x,a0y,a0z,a1x,...,a7z,b0x,...,b7z   (pytorch3d box3d_overlap corner order)
// Every problem is an InputError "FILE:LINE: column NAME: problem".

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/box_iou.h"
#include "geometry/oriented_box.h"

namespace aos::geometry {

enum class BoxCsvLayout { kYaw, kQuaternion, kCorners };

/// What the caller accepts: boxes (yaw or quaternion header) or corners.
enum class BoxCsvFormat { kBoxes, kCorners };

struct BoxPairRow {
  int line = 0;  ///< 1-based line number in the file.
  OrientedBox a, b;
};

struct BoxPairTable {
  BoxCsvLayout layout = BoxCsvLayout::kYaw;
  std::vector<BoxPairRow> rows;
};

/// Parses CSV text; `source` names the file in error messages. Blank lines are skipped;
/// fields may carry surrounding spaces; numbers use the C locale ("1e-3", "nan" is read
/// and then rejected as not finite).
/// @throws InputError "SOURCE:LINE: ..." for a wrong header, a wrong column count, a
///         value that is not a number, not finite, a size <= 0, a zero quaternion or
///         corners that are not a rectangular box.
BoxPairTable parse_box_pairs_csv(std::string_view text, const std::string& source,
                                 BoxCsvFormat format);

/// Reads and parses a file. @throws InputError also if it cannot be read.
BoxPairTable read_box_pairs_csv(const std::filesystem::path& path, BoxCsvFormat format);

/// Parses "cx,cy,cz,sx,sy,sz,yaw" (7 values, yaw in radians) or
/// "cx,cy,cz,sx,sy,sz,qw,qx,qy,qz" (10 values). @throws InputError "FLAG: ...".
OrientedBox parse_box_spec(std::string_view spec, const std::string& flag);

/// "iou,inter_volume,union_volume" then one line per result, 17 significant digits.
std::string format_iou_csv(const std::vector<IouResult>& results);

}  // namespace aos::geometry
