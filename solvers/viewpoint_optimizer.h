#pragma once
// The viewpoint optimiser behind the oracle and the imitation expert
// (docs/benchmark.md, "Viewpoint optimiser"): camera poses (x, z, yaw, pitch) from which
// a target is seen well, as a smooth NLP solved by Ipopt with exact first derivatives
// (automatic differentiation with Ceres' Jet type), from several starts.
//
//   minimise   (x_c / z_c)^2 + (y_c / z_c)^2                    target centred in the image
//              + w_range ((rho - rho*) / rho*)^2                  at a good range
//              + w_facing (1 - cos(front, camera - target)) / 2   its front facing the camera
//   subject to x, z inside a floor rectangle shrunk by the agent radius (bounds)
//              pitch in [-30, 60] deg (bounds; positive looks down)
//              min_range <= rho <= max_range
//              the target centre inside the view frustum with a margin
//              softmin over obstacles of (softmax over footprint edges of the signed
//              distance) >= radius
//              softmin over occluders of (softmax over box faces of softmin(distance of
//              both ends of the line of sight)) >= margin  (a face plane separates them)
// where (x_c, y_c, z_c) is the target centre in the camera frame and rho the horizontal
// camera-to-target distance. The smooth max is log-sum-exp minus log(n) / k and the
// smooth min -log-sum-exp(-k x) / k: neither passes the true max / min, so both
// clearance constraints are conservative. Obstacles and occluders are aggregated into
// one constraint each, which keeps Ipopt's linear systems small.
//
// Ipopt and Ceres types stay in the .cpp file.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/oriented_box.h"

namespace aos::solvers {

struct ViewpointProblem {
  Eigen::Vector3d target_center = Eigen::Vector3d::Zero();  ///< World frame, metres.
  double target_radius_m = 0.2;             ///< Bounding sphere of the target.
  std::vector<std::array<double, 4>> floor_rects;  ///< Convex floor pieces: x0, z0, x1, z1.
  std::vector<std::vector<Eigen::Vector2d>> obstacles;  ///< Blocking footprints, convex, CCW.
  std::vector<geometry::OrientedBox> occluders;  ///< Boxes that may hide the target.
  double camera_height_m = 1.575;
  double agent_radius_m = 0.2;
  double tan_half_hfov = 1.0;  ///< tan(45 deg) for the 90 deg camera.
  double tan_half_vfov = 1.0;
  double min_range_m = 0.5, max_range_m = 2.5, preferred_range_m = 1.4;
  double target_yaw_rad = 0.0;  ///< The target's front is R_y(yaw) * (0, 0, 1).
};

struct ViewpointOptions {
  int starts = 8;               ///< On a ring at the preferred range.
  int max_iterations = 200;
  double tolerance = 1e-6;
  double range_weight = 0.3;
  double facing_weight = 0.1;
  double frustum_margin = 0.8;  ///< Target centre within this fraction of the half-angles.
  double occlusion_margin_m = 0.02;
  double softmax_sharpness = 30.0;  ///< k of log-sum-exp, 1/m.
};

enum class ViewpointStatus {
  kOptimal,         ///< Ipopt converged (to tolerance or an acceptable level).
  kIterationLimit,  ///< Stopped at max_iterations (or time); the point may be infeasible.
  kInfeasible,      ///< Ipopt proved local infeasibility.
  kSolverError,     ///< Anything else Ipopt reports.
};

const char* viewpoint_status_name(ViewpointStatus s);

struct Viewpoint {
  ViewpointStatus status = ViewpointStatus::kSolverError;
  double x = 0, z = 0, yaw_rad = 0, pitch_rad = 0;
  double objective = 0.0;
  double max_violation = 0.0;  ///< Largest constraint violation at the returned point.
  int iterations = 0;
};

struct ViewpointSummary {
  std::vector<Viewpoint> solutions;  ///< One per start that lay on the floor.
  int optimal = 0, iteration_limit = 0, infeasible = 0, solver_error = 0;
  std::string message;  ///< e.g. "8 starts: 6 optimal, 2 infeasible"
};

/// Solves from `options.starts` starting points. Thread-safe, but calls are serialised
/// (Debian's Ipopt links sequential MUMPS, which keeps global state).
ViewpointSummary optimize_viewpoints(const ViewpointProblem& problem, const ViewpointOptions& options = {});

/// The same from given starting points (x, z, yaw, pitch), e.g. the best candidates of a
/// cheap search; starts off every floor piece are skipped.
ViewpointSummary optimize_viewpoints_from(const ViewpointProblem& problem, const ViewpointOptions& options,
                                          const std::vector<std::array<double, 4>>& starts);

/// The objective and constraints in double (g >= 0 is feasible), for checks and tests.
double viewpoint_objective(const ViewpointProblem& p, const ViewpointOptions& o, const Eigen::Vector4d& v);
Eigen::VectorXd viewpoint_constraints(const ViewpointProblem& p, const ViewpointOptions& o, const Eigen::Vector4d& v);
/// Their exact derivatives (the ones Ipopt gets).
Eigen::Vector4d viewpoint_gradient(const ViewpointProblem& p, const ViewpointOptions& o, const Eigen::Vector4d& v);
Eigen::MatrixXd viewpoint_jacobian(const ViewpointProblem& p, const ViewpointOptions& o, const Eigen::Vector4d& v);

}  // namespace aos::solvers
