#include "src/sim/shapes.h"

#include <algorithm>
#include <cmath>

#include "src/common/error.h"

namespace aos::sim {

namespace {

using V3 = Eigen::Vector3d;
using C3 = Eigen::Vector3f;

Primitive box(const V3& center, const V3& size, const Surface& s, double yaw = 0.0) {
  Primitive p;
  p.kind = Primitive::Kind::kBox;
  p.center = center, p.size = size, p.angle = yaw, p.surface = s;
  return p;
}
// A box standing on y = bottom (centre given in x, z).
Primitive block(double x, double bottom, double z, const V3& size, const Surface& s, double yaw = 0.0) {
  return box(V3(x, bottom + size.y() / 2, z), size, s, yaw);
}
Primitive tilted(const V3& center, const V3& size, double pitch, const Surface& s) {
  Primitive p;
  p.kind = Primitive::Kind::kTiltedBox;
  p.center = center, p.size = size, p.angle = pitch, p.surface = s;
  return p;
}
Primitive frustum(const V3& bottom, double r0, double r1, double h, const Surface& s, int seg = 14) {
  Primitive p;
  p.kind = Primitive::Kind::kFrustum;
  p.center = bottom, p.r0 = r0, p.r1 = r1, p.height = h, p.segments = seg, p.surface = s;
  return p;
}
Primitive ellipsoid(const V3& center, const V3& radii, const Surface& s, int rings = 6, int seg = 10) {
  Primitive p;
  p.kind = Primitive::Kind::kEllipsoid;
  p.center = center, p.size = radii, p.rings = rings, p.segments = seg, p.surface = s;
  return p;
}

C3 pick(Random& rng, std::initializer_list<C3> palette) {
  return *(palette.begin() + rng.index(static_cast<int>(palette.size())));
}

// Every random number is drawn in a statement of its own: C++ leaves the order of a call's
// arguments unspecified, and the shipped scenes were made by gcc, which evaluates them right
// to left. Where one call once drew several, they are drawn here in that order (last
// argument first), so that every compiler makes the shipped scenes
// (test Scene.SameBytesAsTheShippedBenchmarksScenes).

/// (uniform(lo.x, hi.x), uniform(lo.y, hi.y), uniform(lo.z, hi.z)), drawn z first.
V3 uniform_v3(Random& rng, const V3& lo, const V3& hi) {
  const double z = rng.uniform(lo.z(), hi.z());
  const double y = rng.uniform(lo.y(), hi.y());
  const double x = rng.uniform(lo.x(), hi.x());
  return V3(x, y, z);
}

Surface wood(Random& rng, bool patterned = true) {
  const C3 base = pick(rng, {C3(0.55f, 0.38f, 0.22f), C3(0.36f, 0.23f, 0.13f), C3(0.74f, 0.6f, 0.42f),
                             C3(0.28f, 0.2f, 0.14f), C3(0.85f, 0.82f, 0.76f)});
  Surface s = random_surface(rng, base, 0.06f, false);
  if (patterned) {
    s.pattern = Pattern::kStripes;
    s.period_m = static_cast<float>(rng.uniform(0.03, 0.12));
    s.color_b = s.color_a * 0.85f;
  }
  return s;
}
Surface fabric(Random& rng) {
  const C3 base = pick(rng, {C3(0.55f, 0.15f, 0.15f), C3(0.2f, 0.3f, 0.55f), C3(0.35f, 0.5f, 0.3f),
                             C3(0.6f, 0.55f, 0.45f), C3(0.3f, 0.3f, 0.32f), C3(0.65f, 0.45f, 0.2f),
                             C3(0.45f, 0.25f, 0.45f)});
  return random_surface(rng, base, 0.08f, rng.chance(0.5));
}
Surface solid(const C3& c) {
  Surface s;
  s.color_a = s.color_b = c;
  return s;
}
Surface metal(Random& rng) {
  return random_surface(rng, pick(rng, {C3(0.7f, 0.7f, 0.72f), C3(0.2f, 0.2f, 0.22f), C3(0.75f, 0.6f, 0.3f)}),
                        0.04f, false);
}
Surface plastic(Random& rng) {
  const bool patterned = rng.chance(0.3);
  return random_surface(rng, pick(rng, {C3(0.85f, 0.2f, 0.15f), C3(0.15f, 0.45f, 0.8f), C3(0.95f, 0.8f, 0.15f),
                                        C3(0.2f, 0.65f, 0.3f), C3(0.9f, 0.9f, 0.9f), C3(0.12f, 0.12f, 0.12f)}),
                        0.05f, patterned);
}
Surface ceramic(Random& rng) {
  const bool patterned = rng.chance(0.4);
  return random_surface(rng, pick(rng, {C3(0.9f, 0.88f, 0.82f), C3(0.3f, 0.45f, 0.6f), C3(0.7f, 0.3f, 0.25f),
                                        C3(0.4f, 0.55f, 0.45f)}),
                        0.05f, patterned);
}
Surface green(Random& rng) {
  Surface s = random_surface(rng, pick(rng, {C3(0.2f, 0.5f, 0.15f), C3(0.15f, 0.38f, 0.2f), C3(0.35f, 0.55f, 0.2f)}),
                             0.05f, false);
  s.pattern = Pattern::kChecker;
  s.period_m = 0.04f;
  s.color_b = s.color_a * 0.7f;
  return s;
}

// --- furniture -----------------------------------------------------------------------

Shape sofa(Random& rng, double scale, double width_lo, double width_hi) {
  Shape shape;
  const Surface cloth = fabric(rng);
  Surface cushion = cloth;
  cushion.color_a *= 1.08f, cushion.color_b *= 1.08f;
  const double w = rng.uniform(width_lo, width_hi) * scale, d = rng.uniform(0.85, 0.95);
  const double seat = 0.42, arm_w = 0.18, back_d = 0.2;
  shape.parts.push_back(block(0, 0.0, 0, V3(w, seat - 0.1, d), cloth));                       // base
  shape.parts.push_back(block(0, 0.0, -d / 2 + back_d / 2, V3(w, rng.uniform(0.8, 0.95), back_d), cloth));  // back
  for (const double sx : {-1.0, 1.0}) {
    shape.parts.push_back(block(sx * (w / 2 - arm_w / 2), 0.0, back_d / 2, V3(arm_w, 0.62, d - back_d), cloth));
  }
  const double inner = w - 2 * arm_w;
  const int cushions = inner > 1.4 ? 3 : (inner > 0.9 ? 2 : 1);
  for (int i = 0; i < cushions; ++i) {
    const double cw = inner / cushions;
    shape.parts.push_back(block(-inner / 2 + cw * (i + 0.5), seat - 0.1, back_d / 2,
                                V3(cw - 0.02, 0.1, d - back_d - 0.02), cushion));
  }
  shape.supports.push_back({V3(0, seat, back_d / 2 + 0.02), inner / 2 - 0.05, (d - back_d) / 2 - 0.08, 0.6});
  return shape;
}

Shape table(Random& rng, double length, double width, double height, bool pedestal) {
  Shape shape;
  const Surface top = wood(rng), leg = rng.chance(0.3) ? metal(rng) : wood(rng, false);
  const double t = 0.04;
  shape.parts.push_back(block(0, height - t, 0, V3(length, t, width), top));
  if (pedestal) {
    shape.parts.push_back(frustum(V3(0, 0, 0), 0.18, 0.05, height - t, leg));
  } else {
    const double l = 0.05;
    for (const double sx : {-1.0, 1.0}) {
      for (const double sz : {-1.0, 1.0}) {
        shape.parts.push_back(block(sx * (length / 2 - 0.06), 0.0, sz * (width / 2 - 0.06), V3(l, height - t, l), leg));
      }
    }
  }
  shape.supports.push_back({V3(0, height, 0), length / 2 - 0.03, width / 2 - 0.03, 10.0});
  return shape;
}

Shape cabinet_like(Random& rng, double w, double h, double d, int doors) {
  Shape shape;
  const Surface body = wood(rng), panel = wood(rng, false), knob = metal(rng);
  shape.parts.push_back(block(0, 0.0, 0, V3(w, h, d), body));
  for (int i = 0; i < doors; ++i) {
    const double pw = w / doors;
    const double x = -w / 2 + pw * (i + 0.5);
    shape.parts.push_back(box(V3(x, h / 2, d / 2 + 0.01), V3(pw - 0.04, h - 0.08, 0.02), panel));
    shape.parts.push_back(box(V3(x + (i % 2 ? -1 : 1) * (pw / 2 - 0.07), h / 2, d / 2 + 0.03), V3(0.02, 0.1, 0.02), knob));
  }
  shape.supports.push_back({V3(0, h, 0), w / 2 - 0.03, d / 2 - 0.03, 10.0});
  return shape;
}

Shape bookshelf(Random& rng, double scale) {
  Shape shape;
  const Surface frame = wood(rng), back = wood(rng, false);
  const double w = rng.uniform(0.8, 1.2) * scale, d = rng.uniform(0.3, 0.36), h = rng.uniform(1.6, 2.0);
  const double t = 0.03;
  shape.parts.push_back(block(0, 0.0, -d / 2 + 0.01, V3(w, h, 0.02), back));
  for (const double sx : {-1.0, 1.0}) shape.parts.push_back(block(sx * (w / 2 - t / 2), 0.0, 0.01, V3(t, h, d - 0.02), frame));
  const int shelves = h > 1.8 ? 5 : 4;
  const double spacing = (h - t) / shelves;
  for (int i = 0; i <= shelves; ++i) {
    const double y = i * spacing;
    shape.parts.push_back(block(0, y, 0.01, V3(w - 2 * t, t, d - 0.02), frame));
    if (i < shelves) {
      shape.supports.push_back({V3(0, y + t, 0.02), (w - 2 * t) / 2 - 0.02, (d - 0.04) / 2 - 0.02, spacing - t - 0.01});
    }
  }
  return shape;
}

Shape chair(Random& rng) {
  Shape shape;
  const Surface frame = wood(rng, false), seat = rng.chance(0.5) ? fabric(rng) : wood(rng);
  const double s = rng.uniform(0.42, 0.5), h = 0.45;
  shape.parts.push_back(block(0, h - 0.05, 0, V3(s, 0.05, s), seat));
  for (const double sx : {-1.0, 1.0})
    for (const double sz : {-1.0, 1.0}) shape.parts.push_back(block(sx * (s / 2 - 0.03), 0.0, sz * (s / 2 - 0.03), V3(0.04, h - 0.05, 0.04), frame));
  shape.parts.push_back(block(0, h, -s / 2 + 0.02, V3(s, rng.uniform(0.4, 0.5), 0.04), frame));
  return shape;
}

Shape floor_lamp(Random& rng) {
  Shape shape;
  const Surface pole = metal(rng);
  Surface shade = random_surface(rng, pick(rng, {C3(0.95f, 0.9f, 0.75f), C3(0.9f, 0.9f, 0.9f), C3(0.8f, 0.6f, 0.4f)}), 0.03f, false);
  const double h = rng.uniform(1.4, 1.65);
  shape.parts.push_back(frustum(V3(0, 0, 0), 0.16, 0.14, 0.03, pole));
  shape.parts.push_back(frustum(V3(0, 0.03, 0), 0.015, 0.015, h, pole, 8));
  shape.parts.push_back(frustum(V3(0, h - 0.05, 0), 0.23, 0.14, 0.3, shade));
  return shape;
}

Shape television(Random& rng) {
  Shape shape;
  const Surface frame = solid(C3(0.06f, 0.06f, 0.07f));
  Surface screen = solid(C3(0.1f, 0.12f, 0.16f));
  const double w = rng.uniform(0.9, 1.3), h = w * 0.58;
  shape.parts.push_back(block(0, 0.0, 0, V3(0.35, 0.02, 0.2), frame));
  shape.parts.push_back(block(0, 0.02, -0.02, V3(0.06, 0.08, 0.04), frame));
  shape.parts.push_back(block(0, 0.1, 0, V3(w, h, 0.05), frame));
  shape.parts.push_back(box(V3(0, 0.1 + h / 2, 0.026), V3(w - 0.04, h - 0.04, 0.004), screen));
  return shape;
}

// --- the six targets -----------------------------------------------------------------

Shape target_box(Random& rng) {
  Shape shape;
  const int variant = rng.index(3);
  const V3 size = variant == 0 ? uniform_v3(rng, V3(0.28, 0.26, 0.28), V3(0.42, 0.4, 0.42))
                : variant == 1 ? uniform_v3(rng, V3(0.45, 0.12, 0.35), V3(0.6, 0.18, 0.45))
                               : uniform_v3(rng, V3(0.25, 0.45, 0.25), V3(0.32, 0.6, 0.32));
  Surface card = rng.chance(0.6) ? random_surface(rng, C3(0.72f, 0.55f, 0.35f), 0.05f, false) : plastic(rng);
  shape.parts.push_back(block(0, 0.0, 0, size, card));
  Surface tape = solid(card.color_a * 0.7f);
  shape.parts.push_back(block(0, size.y(), 0, V3(0.06, 0.004, size.z() + 0.004), tape));
  return shape;
}

Shape target_newspaper(Random& rng) {
  Shape shape;
  Surface paper = random_surface(rng, C3(0.86f, 0.85f, 0.8f), 0.03f, false);
  paper.pattern = Pattern::kStripes;
  paper.period_m = 0.012f;
  paper.color_b = C3(0.45f, 0.45f, 0.45f);
  const double w = rng.uniform(0.28, 0.32), d = rng.uniform(0.38, 0.44);
  switch (rng.index(3)) {
    case 0:  // folded flat
      shape.parts.push_back(block(0, 0.0, 0, V3(w, 0.012, d), paper));
      break;
    case 1:  // two sections, the top one shifted
      shape.parts.push_back(block(0, 0.0, 0, V3(w, 0.01, d), paper));
      shape.parts.push_back(block(0.02, 0.01, 0.02, V3(w - 0.03, 0.008, d - 0.05), paper));
      break;
    default:  // opened into a low tent
      shape.parts.push_back(tilted(V3(0, 0.035, -d / 4 + 0.005), V3(w, 0.008, d / 2), 0.3, paper));
      shape.parts.push_back(tilted(V3(0, 0.035, d / 4 - 0.005), V3(w, 0.008, d / 2), -0.3, paper));
      break;
  }
  return shape;
}

Shape target_garbage_can(Random& rng) {
  Shape shape;
  const Surface body = rng.chance(0.5) ? metal(rng) : plastic(rng);
  Surface rim = body;
  rim.color_a *= 0.75f, rim.color_b *= 0.75f;
  const double h = rng.uniform(0.35, 0.55);
  switch (rng.index(3)) {
    case 0: {
      const double r = rng.uniform(0.14, 0.2);
      shape.parts.push_back(frustum(V3(0, 0, 0), r, r, h, body, 18));
      shape.parts.push_back(frustum(V3(0, h, 0), r + 0.012, r + 0.012, 0.03, rim, 18));
      break;
    }
    case 1: {
      const double r = rng.uniform(0.12, 0.15);
      shape.parts.push_back(frustum(V3(0, 0, 0), r, r + 0.06, h, body, 18));
      shape.parts.push_back(frustum(V3(0, h, 0), r + 0.07, r + 0.07, 0.025, rim, 18));
      break;
    }
    default: {
      const double s = rng.uniform(0.26, 0.34);
      shape.parts.push_back(block(0, 0.0, 0, V3(s, h, s * 0.85), body));
      shape.parts.push_back(block(0, h, 0, V3(s + 0.02, 0.03, s * 0.85 + 0.02), rim));
      shape.parts.push_back(block(0, 0.0, s * 0.425 + 0.02, V3(0.1, 0.03, 0.04), rim));  // pedal
      break;
    }
  }
  return shape;
}

Shape target_watering_can(Random& rng) {
  Shape shape;
  const Surface body = rng.chance(0.5) ? metal(rng) : plastic(rng);
  const int variant = rng.index(3);
  const double h = rng.uniform(0.18, 0.26), r = rng.uniform(0.08, 0.11);
  if (variant == 0) {
    shape.parts.push_back(frustum(V3(0, 0, 0), r, r, h, body));
  } else if (variant == 1) {
    shape.parts.push_back(frustum(V3(0, 0, 0), r + 0.03, r - 0.02, h, body));
  } else {
    shape.parts.push_back(block(0, 0.0, 0, V3(2 * r * 0.8, h, 2 * r * 1.2), body));
  }
  // Spout: a thin tilted box rising forward from the lower front; a rose at its tip.
  const double len = rng.uniform(0.24, 0.32), pitch = -rng.uniform(0.6, 0.85);
  const double cz = r + std::cos(-pitch) * len / 2 - 0.02, cy = h * 0.3 + std::sin(-pitch) * len / 2;
  shape.parts.push_back(tilted(V3(0, cy, cz), V3(0.028, 0.028, len), pitch, body));
  const double tip_z = r + std::cos(-pitch) * len - 0.02, tip_y = h * 0.3 + std::sin(-pitch) * len;
  shape.parts.push_back(frustum(V3(0, tip_y - 0.02, tip_z), 0.02, 0.035, 0.035, body, 10));
  // Handle: two posts and a bar over the back half.
  const double top = h + rng.uniform(0.06, 0.1);
  shape.parts.push_back(block(0, h, -r * 0.75, V3(0.025, top - h, 0.025), body));
  shape.parts.push_back(block(0, h, r * 0.15, V3(0.025, top - h, 0.025), body));
  shape.parts.push_back(block(0, top, -r * 0.3, V3(0.025, 0.025, r * 0.9 + 0.025), body));
  return shape;
}

Shape target_house_plant(Random& rng, bool large) {
  Shape shape;
  Surface pot = random_surface(rng, pick(rng, {C3(0.72f, 0.36f, 0.2f), C3(0.85f, 0.85f, 0.82f), C3(0.2f, 0.2f, 0.22f)}),
                               0.04f, false);
  const Surface leaves = green(rng);
  const double k = large ? rng.uniform(1.6, 2.2) : rng.uniform(0.8, 1.1);
  const double pr = 0.1 * k, ph = 0.17 * k;
  shape.parts.push_back(frustum(V3(0, 0, 0), pr * 0.75, pr, ph, pot));
  switch (rng.index(3)) {
    case 0:  // round bush
      shape.parts.push_back(ellipsoid(V3(0, ph + 0.17 * k, 0), V3(0.2, 0.19, 0.2) * k, leaves));
      break;
    case 1:  // conifer
      shape.parts.push_back(frustum(V3(0, ph, 0), 0.22 * k, 0.0, 0.55 * k, leaves, 12));
      break;
    default: {  // stem with three leaf clusters
      const Surface stem = solid(C3(0.35f, 0.25f, 0.12f));
      shape.parts.push_back(frustum(V3(0, ph, 0), 0.012 * k, 0.01 * k, 0.3 * k, stem, 6));
      shape.parts.push_back(ellipsoid(V3(0, ph + 0.36 * k, 0), V3(0.12, 0.1, 0.12) * k, leaves));
      shape.parts.push_back(ellipsoid(V3(0.1 * k, ph + 0.22 * k, 0.03 * k), V3(0.09, 0.07, 0.09) * k, leaves));
      shape.parts.push_back(ellipsoid(V3(-0.09 * k, ph + 0.18 * k, -0.04 * k), V3(0.09, 0.07, 0.09) * k, leaves));
      break;
    }
  }
  return shape;
}

Shape target_statue(Random& rng, bool large) {
  Shape shape;
  const Surface stone = random_surface(
      rng, pick(rng, {C3(0.82f, 0.8f, 0.76f), C3(0.55f, 0.4f, 0.22f), C3(0.3f, 0.3f, 0.32f)}), 0.04f, false);
  Surface base = stone;
  base.color_a *= 0.8f, base.color_b *= 0.8f;
  const double k = large ? rng.uniform(2.2, 3.0) : rng.uniform(0.8, 1.1);
  shape.parts.push_back(block(0, 0.0, 0, V3(0.14, 0.04, 0.14) * k, base));
  const double b = 0.04 * k;
  switch (rng.index(3)) {
    case 0:  // bust
      shape.parts.push_back(frustum(V3(0, b, 0), 0.045 * k, 0.06 * k, 0.08 * k, stone));
      shape.parts.push_back(ellipsoid(V3(0, b + 0.13 * k, 0), V3(0.04, 0.05, 0.045) * k, stone));
      break;
    case 1:  // abstract column and sphere
      shape.parts.push_back(frustum(V3(0, b, 0), 0.03 * k, 0.02 * k, 0.16 * k, stone, 8));
      shape.parts.push_back(ellipsoid(V3(0, b + 0.2 * k, 0), V3(0.045, 0.045, 0.045) * k, stone));
      break;
    default: {  // standing figure
      shape.parts.push_back(block(0, b, 0, V3(0.05, 0.09, 0.03) * k, stone));
      shape.parts.push_back(block(0, b + 0.09 * k, 0, V3(0.06, 0.08, 0.035) * k, stone));
      shape.parts.push_back(block(0.04 * k, b + 0.1 * k, 0, V3(0.015, 0.07, 0.015) * k, stone));
      shape.parts.push_back(block(-0.04 * k, b + 0.1 * k, 0, V3(0.015, 0.07, 0.015) * k, stone));
      shape.parts.push_back(ellipsoid(V3(0, b + 0.2 * k, 0), V3(0.022, 0.028, 0.024) * k, stone));
      break;
    }
  }
  return shape;
}

// --- world 2's lookalikes of the targets ------------------------------------------------

Shape lookalike(Category c, Random& rng) {
  Shape shape;
  switch (c) {
    case Category::kFigurine: {  // beside statues: an animal on legs, a trophy, a small bust
      const Surface s = random_surface(
          rng, pick(rng, {C3(0.8f, 0.78f, 0.74f), C3(0.6f, 0.45f, 0.25f), C3(0.25f, 0.25f, 0.27f), C3(0.75f, 0.6f, 0.3f)}),
          0.05f, false);
      const double k = rng.uniform(0.8, 1.3);
      switch (rng.index(3)) {
        case 0:  // an animal: a body on four legs with a head
          for (const double x : {-0.04, 0.04}) {
            for (const double z : {-0.025, 0.025}) shape.parts.push_back(block(x * k, 0.0, z * k, V3(0.012, 0.05, 0.012) * k, s));
          }
          shape.parts.push_back(ellipsoid(V3(0, 0.075 * k, 0), V3(0.065, 0.03, 0.035) * k, s));
          shape.parts.push_back(ellipsoid(V3(0.07 * k, 0.11 * k, 0), V3(0.025, 0.025, 0.022) * k, s));
          break;
        case 1:  // a trophy: a base, a stem and a cup
          shape.parts.push_back(block(0, 0.0, 0, V3(0.08, 0.03, 0.08) * k, s));
          shape.parts.push_back(frustum(V3(0, 0.03 * k, 0), 0.012 * k, 0.012 * k, 0.07 * k, s, 8));
          shape.parts.push_back(frustum(V3(0, 0.1 * k, 0), 0.02 * k, 0.055 * k, 0.08 * k, s, 12));
          break;
        default:  // a head on a plinth
          shape.parts.push_back(block(0, 0.0, 0, V3(0.07, 0.1, 0.07) * k, s));
          shape.parts.push_back(ellipsoid(V3(0, 0.14 * k, 0), V3(0.035, 0.045, 0.04) * k, s));
          break;
      }
      break;
    }
    case Category::kJug: {  // beside watering cans: a body, a lip and a side handle, no spout
      const Surface s = rng.chance(0.5) ? ceramic(rng) : metal(rng);
      const double h = rng.uniform(0.16, 0.26), r = rng.uniform(0.06, 0.09);
      shape.parts.push_back(frustum(V3(0, 0, 0), r, r * 0.8, h, s, 14));
      shape.parts.push_back(frustum(V3(0, h, 0), r * 0.8, r * 0.95, 0.03, s, 14));
      shape.parts.push_back(block(0, h * 0.25, -r - 0.02, V3(0.02, h * 0.55, 0.03), s));
      break;
    }
    case Category::kKettle: {  // beside watering cans: a wide body, a short spout, a top handle
      const Surface s = rng.chance(0.6) ? metal(rng) : plastic(rng);
      const double h = rng.uniform(0.14, 0.2), r = rng.uniform(0.08, 0.11);
      shape.parts.push_back(frustum(V3(0, 0, 0), r, r * 0.7, h, s, 14));
      shape.parts.push_back(tilted(V3(0, h * 0.45, r + 0.04), V3(0.025, 0.025, 0.1), -0.7, s));
      shape.parts.push_back(block(0, h, -r * 0.4, V3(0.02, 0.07, 0.02), s));
      shape.parts.push_back(block(0, h, r * 0.4, V3(0.02, 0.07, 0.02), s));
      shape.parts.push_back(block(0, h + 0.07, 0, V3(0.02, 0.02, r * 0.8 + 0.02), s));
      break;
    }
    case Category::kBin: {  // beside garbage cans: a wicker basket or a storage bin
      Surface s = random_surface(rng, pick(rng, {C3(0.7f, 0.55f, 0.35f), C3(0.5f, 0.5f, 0.52f), C3(0.85f, 0.85f, 0.8f)}),
                                 0.05f, false);
      s.pattern = Pattern::kChecker, s.period_m = 0.03f, s.color_b = s.color_a * 0.75f;
      const double h = rng.uniform(0.22, 0.4);
      if (rng.chance(0.5)) {
        const double r = rng.uniform(0.13, 0.2);
        shape.parts.push_back(frustum(V3(0, 0, 0), r * 0.85, r, h, s, 16));
      } else {
        const double w = rng.uniform(0.28, 0.4);
        shape.parts.push_back(block(0, 0.0, 0, V3(w, h, w * 0.7), s));
      }
      break;
    }
    case Category::kMagazine: {  // beside newspapers: a glossy slab, a stack or an open one
      Surface s = plastic(rng);
      s.pattern = Pattern::kGrid, s.period_m = static_cast<float>(rng.uniform(0.04, 0.1));
      const double w = rng.uniform(0.2, 0.23), d = rng.uniform(0.27, 0.3);
      if (rng.chance(0.5)) {
        shape.parts.push_back(block(0, 0.0, 0, V3(w, 0.006, d), s));
      } else {
        shape.parts.push_back(block(0, 0.0, 0, V3(w, 0.006, d), s));
        shape.parts.push_back(block(0.015, 0.006, -0.01, V3(w, 0.006, d), s, 0.2));
        shape.parts.push_back(block(-0.01, 0.012, 0.012, V3(w, 0.006, d), s, -0.15));
      }
      break;
    }
    case Category::kCrate: {  // beside boxes: a slatted crate or a box with a lid
      if (rng.chance(0.5)) {
        Surface s = wood(rng);
        s.period_m = 0.05f;
        const V3 size = uniform_v3(rng, V3(0.3, 0.2, 0.25), V3(0.45, 0.32, 0.35));
        shape.parts.push_back(block(0, 0.0, 0, size, s));
      } else {
        const Surface s = plastic(rng);
        const V3 size = uniform_v3(rng, V3(0.25, 0.15, 0.2), V3(0.4, 0.3, 0.32));
        shape.parts.push_back(block(0, 0.0, 0, size, s));
        shape.parts.push_back(block(0, size.y(), 0, V3(size.x() + 0.02, 0.025, size.z() + 0.02), solid(s.color_a * 0.8f)));
      }
      break;
    }
    case Category::kFlowerPot: {  // beside house plants: flowers in a vase, or a cactus
      const Surface pot = ceramic(rng);
      const double pr = rng.uniform(0.05, 0.08), ph = rng.uniform(0.1, 0.18);
      shape.parts.push_back(frustum(V3(0, 0, 0), pr * 0.8, pr, ph, pot));
      if (rng.chance(0.5)) {
        const Surface stem = solid(C3(0.25f, 0.45f, 0.2f));
        const Surface bloom = solid(pick(rng, {C3(0.9f, 0.2f, 0.3f), C3(0.95f, 0.85f, 0.2f), C3(0.7f, 0.3f, 0.8f), C3(0.95f, 0.95f, 0.95f)}));
        for (int i = 0; i < 3; ++i) {
          const double a = 2.1 * i, x = 0.03 * std::sin(a), z = 0.03 * std::cos(a), h = 0.15 + 0.03 * i;
          shape.parts.push_back(frustum(V3(x, ph, z), 0.006, 0.006, h, stem, 6));
          shape.parts.push_back(ellipsoid(V3(x, ph + h + 0.02, z), V3(0.03, 0.02, 0.03), bloom, 4, 8));
        }
      } else {
        Surface cactus = green(rng);
        cactus.pattern = Pattern::kStripes;
        shape.parts.push_back(ellipsoid(V3(0, ph + 0.08, 0), V3(0.045, 0.1, 0.045), cactus, 6, 10));
      }
      break;
    }
    default:
      AOS_DEMAND(false && "not a distractor category");
  }
  return shape;
}

// --- distractors ---------------------------------------------------------------------

Shape distractor(Category c, Random& rng) {
  Shape shape;
  switch (c) {
    case Category::kBook: {
      const Surface cover = random_surface(rng, uniform_v3(rng, V3(0.1, 0.1, 0.1), V3(0.8, 0.7, 0.7)).cast<float>(), 0.02f, false);
      const bool standing = rng.chance(0.5);
      const V3 size = uniform_v3(rng, V3(0.14, 0.025, 0.2), V3(0.22, 0.05, 0.28));
      shape.parts.push_back(block(0, 0.0, 0, standing ? V3(size.y(), size.z(), size.x()) : size, cover));
      break;
    }
    case Category::kVase: {
      const Surface s = ceramic(rng);
      const double h = rng.uniform(0.18, 0.32), r = rng.uniform(0.05, 0.08);
      shape.parts.push_back(frustum(V3(0, 0, 0), r, r * 1.3, h * 0.7, s));
      shape.parts.push_back(frustum(V3(0, h * 0.7, 0), r * 1.3, r * 0.6, h * 0.3, s));
      break;
    }
    case Category::kBowl: {
      const Surface s = ceramic(rng);
      const double h = rng.uniform(0.05, 0.08), r1 = rng.uniform(0.1, 0.14), r0 = rng.uniform(0.04, 0.06);
      shape.parts.push_back(frustum(V3(0, 0, 0), r0, r1, h, s));
      break;
    }
    case Category::kPlate: {
      const Surface s = ceramic(rng);
      shape.parts.push_back(frustum(V3(0, 0, 0), 0.07, rng.uniform(0.1, 0.13), 0.02, s));
      break;
    }
    case Category::kLaptop: {
      const Surface s = metal(rng);
      const double w = rng.uniform(0.3, 0.36), d = rng.uniform(0.21, 0.25);
      shape.parts.push_back(block(0, 0.0, 0, V3(w, 0.02, d), s));
      shape.parts.push_back(tilted(V3(0, 0.02 + d * 0.47, -d / 2 - 0.02), V3(w, 0.012, d), -1.35, s));
      break;
    }
    case Category::kRemoteControl:
      shape.parts.push_back(block(0, 0.0, 0, V3(0.05, 0.022, rng.uniform(0.15, 0.2)), solid(C3(0.1f, 0.1f, 0.11f))));
      break;
    case Category::kPillow: {
      const Surface s = fabric(rng);
      const double rz = rng.uniform(0.16, 0.22), rx = rng.uniform(0.18, 0.24);
      shape.parts.push_back(ellipsoid(V3(0, 0.07, 0), V3(rx, 0.07, rz), s));
      break;
    }
    case Category::kTableLamp: {
      const Surface base = ceramic(rng);
      Surface shade = random_surface(rng, C3(0.95f, 0.9f, 0.78f), 0.04f, false);
      shape.parts.push_back(frustum(V3(0, 0, 0), 0.08, 0.05, 0.22, base));
      shape.parts.push_back(frustum(V3(0, 0.22, 0), 0.16, 0.1, 0.18, shade));
      break;
    }
    case Category::kCandle: {
      const double h = rng.uniform(0.08, 0.2);
      shape.parts.push_back(frustum(V3(0, 0, 0), 0.03, 0.03, h, random_surface(rng, C3(0.95f, 0.92f, 0.85f), 0.05f, false), 10));
      shape.parts.push_back(ellipsoid(V3(0, h + 0.015, 0), V3(0.008, 0.015, 0.008), solid(C3(1.0f, 0.8f, 0.2f)), 4, 6));
      break;
    }
    case Category::kMug: {
      const Surface s = ceramic(rng);
      shape.parts.push_back(frustum(V3(0, 0, 0), 0.04, 0.042, 0.095, s, 12));
      shape.parts.push_back(block(0.055, 0.02, 0, V3(0.02, 0.055, 0.015), s));
      break;
    }
    case Category::kPictureFrame: {
      const Surface s = wood(rng, false);
      const double w = rng.uniform(0.15, 0.25), h = rng.uniform(0.18, 0.3);
      shape.parts.push_back(tilted(V3(0, h / 2 * 0.98, 0), V3(w, h, 0.02), -0.15, s));
      break;
    }
    case Category::kClock: {
      const Surface body = wood(rng, false);
      const double s = rng.uniform(0.14, 0.22);
      shape.parts.push_back(block(0, 0.0, 0, V3(s, s, 0.07), body));
      shape.parts.push_back(box(V3(0, s / 2, 0.036), V3(s * 0.75, s * 0.75, 0.004), solid(C3(0.95f, 0.95f, 0.9f))));
      break;
    }
    default:
      return lookalike(c, rng);
  }
  return shape;
}

}  // namespace

Surface random_surface(Random& rng, const Eigen::Vector3f& base, float variation, bool patterned) {
  Surface s;
  for (int i = 0; i < 3; ++i) {
    s.color_a[i] = std::clamp(base[i] + static_cast<float>(rng.uniform(-variation, variation)), 0.0f, 1.0f);
  }
  s.color_b = s.color_a * static_cast<float>(rng.uniform(0.7, 0.88));
  if (patterned) {
    const int k = rng.index(3);
    s.pattern = k == 0 ? Pattern::kStripes : (k == 1 ? Pattern::kChecker : Pattern::kGrid);
    s.period_m = static_cast<float>(rng.uniform(0.05, 0.35));
  }
  return s;
}

Shape make_shape(Category category, Random& rng, double scale) {
  switch (category) {
    case Category::kSofa: return sofa(rng, scale, 1.8, 2.4);
    case Category::kArmchair: return sofa(rng, 1.0, 0.8, 1.0);
    case Category::kCoffeeTable: {
      const double h = rng.uniform(0.4, 0.48), w = rng.uniform(0.5, 0.7), l = rng.uniform(0.9, 1.3) * scale;
      return table(rng, l, w, h, false);
    }
    case Category::kSideTable: {
      const double s = rng.uniform(0.45, 0.6);
      const bool pedestal = rng.chance(0.4);
      return table(rng, s, s, rng.uniform(0.5, 0.62), pedestal);
    }
    case Category::kDiningTable: {
      const double w = rng.uniform(0.8, 0.95), l = rng.uniform(1.2, 1.7) * scale;
      return table(rng, l, w, 0.75, false);
    }
    case Category::kTVStand: {
      const double d = rng.uniform(0.4, 0.48), h = rng.uniform(0.45, 0.55), w = rng.uniform(1.3, 1.8) * scale;
      return cabinet_like(rng, w, h, d, 2);
    }
    case Category::kCabinet: {
      const int doors = rng.chance(0.5) ? 2 : 1;
      const double d = rng.uniform(0.4, 0.5), h = rng.uniform(0.75, 1.0), w = rng.uniform(0.6, 1.1);
      return cabinet_like(rng, w, h, d, doors);
    }
    case Category::kBookshelf: return bookshelf(rng, scale);
    case Category::kChair: return chair(rng);
    case Category::kFloorLamp: return floor_lamp(rng);
    case Category::kTelevision: return television(rng);
    case Category::kRug: {
      Shape shape;
      Surface s = fabric(rng);
      if (s.pattern == Pattern::kSolid) s.pattern = Pattern::kGrid, s.period_m = 0.3f;
      const double d = rng.uniform(1.2, 2.0) * scale, w = rng.uniform(1.6, 2.6) * scale;
      shape.parts.push_back(block(0, 0.0, 0, V3(w, 0.01, d), s));
      return shape;
    }
    case Category::kBox: return target_box(rng);
    case Category::kNewspaper: return target_newspaper(rng);
    case Category::kGarbageCan: return target_garbage_can(rng);
    case Category::kWateringCan: return target_watering_can(rng);
    case Category::kHousePlant: return target_house_plant(rng, scale > 1.5);
    case Category::kStatue: return target_statue(rng, scale > 1.5);
    case Category::kFloor: case Category::kWall: case Category::kCeiling: case Category::kDoor:
    case Category::kWindow:
      AOS_DEMAND(false && "structure has no shape recipe");
      return {};
    default: return distractor(category, rng);
  }
}

void scale_shape(Shape& shape, double k) {
  AOS_DEMAND(k > 0);
  for (Primitive& p : shape.parts) {
    p.center *= k;
    if (p.kind != Primitive::Kind::kFrustum) p.size *= k;
    p.r0 *= k, p.r1 *= k, p.height *= k;
  }
  for (Shape::Support& s : shape.supports) {
    s.center *= k, s.half_x *= k, s.half_z *= k, s.clearance *= k;
  }
}

geometry::OrientedBox emit(const Shape& shape, MeshBuilder& b) {
  for (const Primitive& p : shape.parts) {
    switch (p.kind) {
      case Primitive::Kind::kBox: b.box(p.center, p.size, p.surface, p.angle); break;
      case Primitive::Kind::kTiltedBox: b.tilted_box(p.center, p.size, p.angle, p.surface); break;
      case Primitive::Kind::kFrustum: b.frustum(p.center, p.r0, p.r1, p.height, p.segments, p.surface); break;
      case Primitive::Kind::kEllipsoid: b.ellipsoid(p.center, p.size, p.rings, p.segments, p.surface); break;
    }
  }
  return b.finish();
}

Eigen::AlignedBox3d local_bounds(const Shape& shape) {
  MeshBuilder builder = MeshBuilder::bounds_only(Eigen::Vector3d::Zero(), 0.0);
  const geometry::OrientedBox box = emit(shape, builder);
  return Eigen::AlignedBox3d(box.center - box.size / 2, box.center + box.size / 2);
}

}  // namespace aos::sim
