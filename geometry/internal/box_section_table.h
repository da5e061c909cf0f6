#pragma once
// Which edges of a parallelepiped a plane crosses, in cyclic order, for every way the
// plane can split the 8 vertices. Private to geometry/ (used by box_iou_fast).
//
// Vertex v (0..7) of the parallelepiped c + M u, u in [-1,1]^3, has u_g = +1 exactly when
// bit g of v is set. `outside` is the bit mask of the vertices strictly beyond the plane.
// kSectionTable[outside] lists the crossed edges around the cross-section polygon, each
// as (inside vertex, outside vertex). Every parallelepiped shares the cube's combinatorics,
// so one table serves all. A mask no plane can produce (152 of the 256, e.g. two diagonal
// corners of a face beyond and the other two not, or a path of four vertices whose cut
// would be a skew hexagon) is marked invalid: it can only come from rounding on
// near-coplanar faces, and the caller then uses a method that needs no table.

#include <array>
#include <cstdint>

namespace aos::geometry::internal {

struct SectionEdges {
  bool valid = false;
  int count = 0;  // crossed edges = polygon vertices, 3..6 (0 for masks 0 and 255)
  std::array<std::uint8_t, 6> inside{};
  std::array<std::uint8_t, 6> outside{};
};

// Face f = 2 * axis + side; its vertices in cyclic order.
constexpr std::array<int, 4> cube_face_cycle(int face) {
  const int axis = face / 2, side = face % 2;
  const int p = (axis + 1) % 3, q = (axis + 2) % 3;
  const int bits[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  std::array<int, 4> cycle{};
  for (int c = 0; c < 4; ++c) {
    cycle[c] = (side << axis) | (bits[c][0] << p) | (bits[c][1] << q);
  }
  return cycle;
}

// The splits a plane w . u > theta makes of the cube's vertices: the 104 threshold
// functions of three variables, all realised by integer weights |w_g| <= 2 and
// half-integer thresholds.
constexpr std::array<bool, 256> plane_splits() {
  std::array<bool, 256> realised{};
  for (int w0 = -2; w0 <= 2; ++w0) {
    for (int w1 = -2; w1 <= 2; ++w1) {
      for (int w2 = -2; w2 <= 2; ++w2) {
        for (int twice_theta = -13; twice_theta <= 13; twice_theta += 2) {
          unsigned mask = 0;
          for (int v = 0; v < 8; ++v) {
            const int dot = ((v & 1) ? w0 : -w0) + ((v & 2) ? w1 : -w1) + ((v & 4) ? w2 : -w2);
            if (2 * dot > twice_theta) mask |= 1u << v;
          }
          realised[mask] = true;
        }
      }
    }
  }
  return realised;
}

constexpr SectionEdges make_section_edges(unsigned outside, bool plane_split) {
  SectionEdges result;
  if (!plane_split) return result;
  if (outside == 0 || outside == 255) {
    result.valid = true;
    return result;
  }
  auto beyond = [&](int v) { return ((outside >> v) & 1u) != 0; };
  // The two crossed edges of each face, as vertex pairs (none when the face is uncut).
  int face_edges[6][2][2] = {};
  int face_crossings[6] = {};
  for (int f = 0; f < 6; ++f) {
    const std::array<int, 4> cycle = cube_face_cycle(f);
    for (int c = 0; c < 4; ++c) {
      const int v0 = cycle[c], v1 = cycle[(c + 1) % 4];
      if (beyond(v0) == beyond(v1)) continue;
      if (face_crossings[f] == 2) return result;  // 4 crossings (unreachable for a plane)
      face_edges[f][face_crossings[f]][0] = v0;
      face_edges[f][face_crossings[f]][1] = v1;
      ++face_crossings[f];
    }
  }
  // Distinct crossed edges of the whole box.
  int total = 0;
  for (int v = 0; v < 8; ++v) {
    for (int g = 0; g < 3; ++g) {
      const int w = v ^ (1 << g);
      if (v < w && beyond(v) != beyond(w)) ++total;
    }
  }
  if (total > 6) return result;
  auto same_edge = [](const int (&e)[2], int a, int b) {
    return (e[0] == a && e[1] == b) || (e[0] == b && e[1] == a);
  };
  // Walk: edge -> a face through it -> that face's other crossed edge -> ...
  int first_face = 0;
  while (face_crossings[first_face] == 0) ++first_face;
  int a = face_edges[first_face][0][0], b = face_edges[first_face][0][1];
  int face = first_face;
  for (int step = 0; step < total; ++step) {
    result.inside[step] = static_cast<std::uint8_t>(beyond(a) ? b : a);
    result.outside[step] = static_cast<std::uint8_t>(beyond(a) ? a : b);
    const int next = same_edge(face_edges[face][0], a, b) ? 1 : 0;
    a = face_edges[face][next][0];
    b = face_edges[face][next][1];
    int other = -1;  // the second face containing edge (a, b)
    for (int f = 0; f < 6; ++f) {
      if (f == face || face_crossings[f] != 2) continue;
      if (same_edge(face_edges[f][0], a, b) || same_edge(face_edges[f][1], a, b)) other = f;
    }
    if (other < 0) return result;
    face = other;
  }
  // One cycle through every crossed edge: closes on the start and repeats no edge (two
  // opposite corners beyond would give two triangles).
  if (!same_edge(face_edges[first_face][0], a, b)) return result;
  for (int i = 0; i < total; ++i) {
    for (int j = i + 1; j < total; ++j) {
      if (result.inside[i] == result.inside[j] && result.outside[i] == result.outside[j]) {
        return result;
      }
    }
  }
  result.count = total;
  result.valid = true;
  return result;
}

constexpr std::array<SectionEdges, 256> make_section_table() {
  const std::array<bool, 256> realised = plane_splits();
  std::array<SectionEdges, 256> table{};
  for (unsigned mask = 0; mask < 256; ++mask) {
    table[mask] = make_section_edges(mask, realised[mask]);
  }
  return table;
}

inline constexpr std::array<SectionEdges, 256> kSectionTable = make_section_table();

}  // namespace aos::geometry::internal
