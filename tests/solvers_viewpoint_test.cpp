// The Ipopt viewpoint optimiser: exact derivatives against finite differences (and a
// checker that rejects a wrong Jacobian), solutions checked with exact geometry, an
// infeasible problem reported as infeasible, and no banner.
#include <chrono>
#include <functional>

#include <gtest/gtest.h>

#include "src/benchmark/viewpoints.h"
#include "src/common/random.h"
#include "src/sim/env.h"

namespace aos::benchmark {
namespace {

// Largest |analytic - central difference| relative to max(1, |value|) over entries.
double derivative_error(const std::function<Eigen::VectorXd(const Eigen::Vector4d&)>& f,
                        const Eigen::MatrixXd& analytic, const Eigen::Vector4d& x) {
  double worst = 0.0;
  for (int j = 0; j < 4; ++j) {
    const double h = 1e-6;
    Eigen::Vector4d xp = x, xm = x;
    xp[j] += h, xm[j] -= h;
    const Eigen::VectorXd fd = (f(xp) - f(xm)) / (2 * h);
    for (int i = 0; i < fd.size(); ++i) {
      worst = std::max(worst, std::abs(fd[i] - analytic(i, j)) / std::max(1.0, std::abs(fd[i])));
    }
  }
  return worst;
}

struct SceneProblem {
  sim::Scene scene;
  solvers::ViewpointProblem problem;
  solvers::ViewpointOptions options;
  explicit SceneProblem(int room, std::uint64_t seed, sim::Category target)
      : scene(sim::generate_scene({room, seed, target})),
        problem(viewpoint_problem(scene, {}, geometry::PinholeCamera{}, 0.5, 2.5)) {}
};

TEST(ViewpointDerivatives, MatchFiniteDifferencesAndAWrongJacobianIsRejected) {
  const SceneProblem sp(5, 3, sim::Category::kStatue);
  ASSERT_GT(sp.problem.obstacles.size(), 0u);
  ASSERT_GT(sp.problem.occluders.size(), 0u);
  Random rng(1);
  const Eigen::Vector3d c = sp.problem.target_center;
  for (int k = 0; k < 25; ++k) {
    const Eigen::Vector4d x(c.x() + rng.uniform(-2, 2), c.z() + rng.uniform(-2, 2), rng.uniform(-3, 3),
                            rng.uniform(-0.5, 1.0));
    const auto g = [&](const Eigen::Vector4d& v) { return solvers::viewpoint_constraints(sp.problem, sp.options, v); };
    const auto f = [&](const Eigen::Vector4d& v) {
      return Eigen::VectorXd::Constant(1, solvers::viewpoint_objective(sp.problem, sp.options, v));
    };
    const Eigen::MatrixXd J = solvers::viewpoint_jacobian(sp.problem, sp.options, x);
    const Eigen::MatrixXd grad = solvers::viewpoint_gradient(sp.problem, sp.options, x).transpose();
    EXPECT_LT(derivative_error(g, J, x), 1e-5) << "point " << k;
    EXPECT_LT(derivative_error(f, grad, x), 1e-5) << "point " << k;
    // The same check fails for a Jacobian with one wrong column.
    Eigen::MatrixXd wrong = J;
    wrong.col(2) *= 1.1;
    wrong(0, 0) += 0.05;
    EXPECT_GT(derivative_error(g, wrong, x), 1e-3) << "point " << k;
  }
}

TEST(ViewpointOptimizer, SolutionsHoldUnderExactGeometry) {
  int scenes = 0, scenes_with_view = 0, optimal = 0;
  double seconds = 0;
  for (int room = 1; room <= 30; room += 3) {
    for (const sim::Category target : {sim::Category::kBox, sim::Category::kHousePlant}) {
      const sim::Scene scene = sim::generate_scene({room, 7, target});
      const geometry::FreeSpace space(scene.room);
      const sim::TargetViews views(scene, geometry::PinholeCamera{});
      const auto t0 = std::chrono::steady_clock::now();
      const ViewpointSearch search = search_viewpoints(scene, space, views, 0.4, 0.5, 2.5);
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++scenes;
      scenes_with_view += !search.accepted.empty();
      for (const CheckedViewpoint& c : search.checked) {
        if (c.solution.status != solvers::ViewpointStatus::kOptimal) continue;
        ++optimal;
        // The NLP's constraints hold, and the exact checks agree with them.
        EXPECT_LE(c.solution.max_violation, 1e-6);
        EXPECT_GE(c.solution.pitch_rad, -30 * 3.14159265358979323846 / 180 - 1e-12);
        EXPECT_LE(c.solution.pitch_rad, 60 * 3.14159265358979323846 / 180 + 1e-12);
        EXPECT_TRUE(c.free) << "room " << room << ": an optimal viewpoint overlaps an obstacle";
        EXPECT_GT(c.visible_fraction, 0.0) << "room " << room << ": an optimal viewpoint does not see the target";
      }
    }
  }
  EXPECT_GE(scenes_with_view, scenes * 8 / 10);
  EXPECT_GT(optimal, scenes * 3);
  RecordProperty("seconds_per_scene", std::to_string(seconds / scenes));
}

TEST(ViewpointOptimizer, InfeasibleProblemIsReportedNotPosed) {
  // A target inside a large block: every point within the maximum range lies in it.
  solvers::ViewpointProblem p;
  p.target_center = {5, 0.5, 5};
  p.floor_rects = {{0, 0, 10, 10}};
  p.obstacles = {{{2, 2}, {8, 2}, {8, 8}, {2, 8}}};
  const solvers::ViewpointSummary s = solvers::optimize_viewpoints(p);
  ASSERT_FALSE(s.solutions.empty());
  EXPECT_EQ(s.optimal, 0) << s.message;
  EXPECT_GT(s.infeasible, 0) << s.message;
  for (const auto& v : s.solutions) EXPECT_NE(v.status, solvers::ViewpointStatus::kOptimal);
}

TEST(ViewpointOptimizer, PrintsNothing) {
  const SceneProblem sp(2, 1, sim::Category::kBox);
  testing::internal::CaptureStdout();
  solvers::optimize_viewpoints(sp.problem);
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
}

}  // namespace
}  // namespace aos::benchmark
