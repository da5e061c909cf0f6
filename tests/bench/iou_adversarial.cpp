// Adversarial IoU: `iou_adversarial [--pairs N] [--exact-every K] [--seed S]`
// (docs/reliability.md). Draws N box pairs from ten families of random and degenerate
// cases and checks that the fast IoU is never NaN and never leaves [0, 1], and that on
// every K-th pair it agrees with the exact IoU to 1e-9. Prints one row per family and
// exits 1 on any violation. ctest runs a short pass; the 10-million pass is run by hand.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include <Eigen/Geometry>

#include "geometry/box_iou.h"

namespace {

using aos::geometry::OrientedBox;
using Eigen::Vector3d;

constexpr double kAgreement = 1e-9;

enum Family {
  kRandom, kTouching, kNested, kCoplanar, kNearParallel, kHugeTiny, kFarAway, kNearIdentical, kIdentical,
  kDisjoint, kFamilyCount
};
const char* kNames[kFamilyCount] = {"random",   "touching",      "nested",    "coplanar",  "near-parallel",
                                    "huge/tiny", "1 km offset", "near-identical", "identical", "disjoint"};

struct Stats {
  long long pairs = 0, bad = 0, compared = 0;
  double min_iou = 1.0, max_iou = 0.0, max_difference = 0.0;
};

class PairMaker {
 public:
  explicit PairMaker(std::uint64_t seed) : rng_(seed) {}

  std::pair<OrientedBox, OrientedBox> make(Family family) {
    switch (family) {
      case kRandom: return {box(1.0, 0.05, 3.0), box(1.0, 0.05, 3.0)};
      case kTouching: {  // B = A moved by exactly its extent along one of its own axes
        const OrientedBox a = box(1.0, 0.1, 2.0);
        OrientedBox b = a;
        const int axis = static_cast<int>(rng_() % 3);
        b.center += a.rotation.col(axis) * a.size[axis] * (rng_() % 2 ? 1.0 : -1.0);
        return {a, b};
      }
      case kNested: {  // B strictly inside A, or A inside B
        const OrientedBox a = box(1.0, 0.5, 3.0);
        OrientedBox b = a;
        b.size = a.size * uniform(0.01, 0.5);
        b.center += a.rotation * (a.size - b.size).cwiseProduct(Vector3d(u(), u(), u())) * 0.5;
        return rng_() % 2 ? std::pair{a, b} : std::pair{b, a};
      }
      case kCoplanar: {  // same rotation, one face of B in a face plane of A
        const OrientedBox a = box(1.0, 0.1, 2.0);
        OrientedBox b = a;
        b.size = Vector3d(uniform(0.1, 2.0), uniform(0.1, 2.0), uniform(0.1, 2.0));
        const int axis = static_cast<int>(rng_() % 3);
        Vector3d local(u() * a.size.x(), u() * a.size.y(), u() * a.size.z());
        local[axis] = 0.5 * (a.size[axis] - b.size[axis]);
        b.center = a.center + a.rotation * local;
        return {a, b};
      }
      case kNearParallel: {  // B = A turned by 1e-12 .. 1e-6 rad and nudged
        const OrientedBox a = box(1.0, 0.1, 2.0);
        OrientedBox b = a;
        const double angle = std::pow(10.0, uniform(-12.0, -6.0));
        b.rotation = Eigen::AngleAxisd(angle, axis()).toRotationMatrix() * a.rotation;
        b.center += Vector3d(u(), u(), u()) * 0.3;
        return {a, b};
      }
      case kHugeTiny: {  // sizes from 1e-6 m to 1e4 m, overlapping centres
        auto s = [&] { return std::pow(10.0, uniform(-6.0, 4.0)); };
        OrientedBox a = box(0.0, 1.0, 1.0), b = box(0.0, 1.0, 1.0);
        a.size = Vector3d(s(), s(), s());
        b.size = Vector3d(s(), s(), s());
        b.center = a.center + Vector3d(u(), u(), u()).cwiseProduct(a.size) * 0.5;
        return {a, b};
      }
      case kFarAway: {  // an ordinary overlapping pair 1 km from the origin
        const Vector3d offset = axis() * 1000.0;
        OrientedBox a = box(0.5, 0.1, 2.0), b = box(0.5, 0.1, 2.0);
        a.center += offset, b.center += offset;
        return {a, b};
      }
      case kNearIdentical: {  // B = A with every value nudged by 1e-15 .. 1e-5 relative
        const OrientedBox a = box(1.0, 0.1, 2.0);
        OrientedBox b = a;
        const double eps = std::pow(10.0, uniform(-15.0, -5.0));
        b.center += Vector3d(u(), u(), u()) * eps;
        b.size = a.size.cwiseProduct(Vector3d::Ones() + Vector3d(u(), u(), u()) * eps);
        b.rotation = Eigen::AngleAxisd(eps, axis()).toRotationMatrix() * a.rotation;
        return {a, b};
      }
      case kIdentical: {
        const OrientedBox a = box(1.0, 0.01, 5.0);
        return {a, a};
      }
      case kDisjoint: {
        OrientedBox a = box(1.0, 0.1, 2.0), b = box(1.0, 0.1, 2.0);
        b.center = a.center + axis() * uniform(3.5, 100.0);
        return {a, b};
      }
      default: std::abort();
    }
  }

 private:
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  double u() { return uniform(-1.0, 1.0); }
  Vector3d axis() {
    std::normal_distribution<double> n;
    Vector3d v(n(rng_), n(rng_), n(rng_));
    return v.norm() > 1e-6 ? v.normalized() : Vector3d::UnitX();
  }
  // Half the boxes yaw-only (the AOS case), half a general rotation.
  OrientedBox box(double spread, double min_size, double max_size) {
    OrientedBox b;
    b.center = Vector3d(u(), u(), u()) * spread;
    b.size = Vector3d(uniform(min_size, max_size), uniform(min_size, max_size), uniform(min_size, max_size));
    if (rng_() % 2) {
      b.rotation = aos::geometry::yaw_rotation(uniform(-M_PI, M_PI));
    } else {
      std::normal_distribution<double> n;
      Eigen::Quaterniond q(n(rng_), n(rng_), n(rng_), n(rng_));
      if (q.norm() < 1e-6) q = Eigen::Quaterniond::Identity();
      b.rotation = q.normalized().toRotationMatrix();
    }
    return b;
  }

  std::mt19937_64 rng_;
};

// The box as aos_iou's --a quaternion form, to reproduce a violation.
std::string spec(const OrientedBox& b) {
  const Eigen::Quaterniond q(b.rotation);
  char text[512];
  std::snprintf(text, sizeof text, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g", b.center.x(),
                b.center.y(), b.center.z(), b.size.x(), b.size.y(), b.size.z(), q.w(), q.x(), q.y(), q.z());
  return text;
}

long long flag_value(int argc, char** argv, const std::string& name, long long fallback) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (argv[i] == name) {
      char* end = nullptr;
      const long long v = std::strtoll(argv[i + 1], &end, 10);
      if (*end != '\0' || v < 1) {
        std::fprintf(stderr, "iou_adversarial: %s: expected a positive integer, got '%s'\n", name.c_str(), argv[i + 1]);
        std::exit(2);
      }
      return v;
    }
  }
  return fallback;
}

}  // namespace

int main(int argc, char** argv) {
  const long long pairs = flag_value(argc, argv, "--pairs", 10'000'000);
  const long long exact_every = flag_value(argc, argv, "--exact-every", 1000);
  const auto seed = static_cast<std::uint64_t>(flag_value(argc, argv, "--seed", 2026));
  PairMaker maker(seed);
  Stats stats[kFamilyCount];
  const auto t0 = std::chrono::steady_clock::now();
  double exact_seconds = 0.0;
  for (long long i = 0; i < pairs; ++i) {
    const auto family = static_cast<Family>(i % kFamilyCount);
    const auto [a, b] = maker.make(family);
    Stats& s = stats[family];
    ++s.pairs;
    const double fast = aos::geometry::box_iou_fast(a, b).iou;
    if (!(fast >= 0.0 && fast <= 1.0)) {  // also catches NaN
      if (s.bad++ < 3) std::fprintf(stderr, "%s pair %lld: fast IoU %.17g\n", kNames[family], i, fast);
      continue;
    }
    s.min_iou = std::min(s.min_iou, fast);
    s.max_iou = std::max(s.max_iou, fast);
    if ((i / kFamilyCount) % exact_every == 0) {
      const auto e0 = std::chrono::steady_clock::now();
      const double exact = aos::geometry::box_iou_exact(a, b).iou;
      exact_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - e0).count();
      ++s.compared;
      const double d = std::abs(exact - fast);
      s.max_difference = std::max(s.max_difference, d);
      if (!(d <= kAgreement)) {
        if (s.bad++ < 3) {
          std::fprintf(stderr, "%s pair %lld: fast %.17g, exact %.17g: aos_iou --a %s --b %s\n", kNames[family], i,
                       fast, exact, spec(a).c_str(), spec(b).c_str());
        }
      }
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%-15s %10s %8s %8s %8s %9s %10s\n", "family", "pairs", "min IoU", "max IoU", "exact", "max |d|", "violations");
  long long bad = 0, total = 0, compared = 0;
  for (int f = 0; f < kFamilyCount; ++f) {
    const Stats& s = stats[f];
    std::printf("%-15s %10lld %8.4f %8.4f %8lld %9.2e %10lld\n", kNames[f], s.pairs, s.min_iou, s.max_iou, s.compared,
                s.max_difference, s.bad);
    bad += s.bad, total += s.pairs, compared += s.compared;
  }
  std::printf("%lld pairs (%lld also exact) in %.1f s (exact %.1f s); violations: %lld\n", total, compared, seconds,
              exact_seconds, bad);
  return bad == 0 ? 0 : 1;
}
