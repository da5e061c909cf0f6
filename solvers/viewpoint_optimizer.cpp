#include "solvers/viewpoint_optimizer.h"

#include <IpIpoptApplication.hpp>
#include <IpIpoptData.hpp>
#include <IpTNLP.hpp>
#include <ceres/jet.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <vector>

namespace aos::solvers {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegree = kPi / 180.0;
using Jet = ceres::Jet<double, 4>;

template <typename T>
T smooth_max(const T* x, int n, double k) {
  T m = x[0];
  for (int i = 1; i < n; ++i) {
    if (x[i] > m) m = x[i];
  }
  T sum = T(0.0);
  for (int i = 0; i < n; ++i) sum += exp(k * (x[i] - m));
  return m + log(sum) / k - std::log(static_cast<double>(n)) / k;
}

// Never above the true minimum: -(1/k) log sum exp(-k x).
template <typename T>
T smooth_min(const T* x, int n, double k) {
  T m = x[0];
  for (int i = 1; i < n; ++i) {
    if (x[i] < m) m = x[i];
  }
  T sum = T(0.0);
  for (int i = 0; i < n; ++i) sum += exp(-k * (x[i] - m));
  return m - log(sum) / k;
}

template <typename T>
T smooth_min2(const T& a, const T& b, double k) {
  const T x[2] = {a, b};
  return smooth_min(x, 2, k);
}

// Camera frame coordinates of the target centre (x right, y down, z forward).
template <typename T>
void camera_coordinates(const ViewpointProblem& p, const T* v, T* c) {
  const T sy = sin(v[2]), cy = cos(v[2]), sp = sin(v[3]), cp = cos(v[3]);
  const T fwd[3] = {sy * cp, -sp, cy * cp};
  const T down[3] = {-sy * sp, -cp, -cy * sp};
  // x_C = down x forward.
  const T right[3] = {down[1] * fwd[2] - down[2] * fwd[1], down[2] * fwd[0] - down[0] * fwd[2],
                      down[0] * fwd[1] - down[1] * fwd[0]};
  const T d[3] = {p.target_center.x() - v[0], T(p.target_center.y() - p.camera_height_m), p.target_center.z() - v[1]};
  c[0] = d[0] * right[0] + d[1] * right[1] + d[2] * right[2];
  c[1] = d[0] * down[0] + d[1] * down[1] + d[2] * down[2];
  c[2] = d[0] * fwd[0] + d[1] * fwd[1] + d[2] * fwd[2];
}

template <typename T>
T horizontal_range(const ViewpointProblem& p, const T* v) {
  const T dx = p.target_center.x() - v[0], dz = p.target_center.z() - v[1];
  return sqrt(dx * dx + dz * dz);
}

template <typename T>
T objective(const ViewpointProblem& p, const ViewpointOptions& o, const T* v) {
  T c[3];
  camera_coordinates(p, v, c);
  const T u = c[0] / c[2], w = c[1] / c[2];
  const T rho = horizontal_range(p, v);
  const T r = (rho - p.preferred_range_m) / p.preferred_range_m;
  // Facing: cosine between the target's front and the direction to the camera.
  const T facing = (std::sin(p.target_yaw_rad) * (v[0] - p.target_center.x()) +
                    std::cos(p.target_yaw_rad) * (v[1] - p.target_center.z())) / rho;
  return u * u + w * w + o.range_weight * r * r + o.facing_weight * (1.0 - facing) / 2.0;
}

// Range (2), frustum (5), and one aggregated constraint each for obstacles and occluders:
// a smooth minimum over them keeps Ipopt's linear systems tiny (the solve time is
// dominated by the factorisations, not by evaluating the functions).
int constraint_count(const ViewpointProblem& p) {
  return 2 + 5 + (p.obstacles.empty() ? 0 : 1) + (p.occluders.empty() ? 0 : 1);
}

template <typename T>
void constraints(const ViewpointProblem& p, const ViewpointOptions& o, const T* v, T* g) {
  const double k = o.softmax_sharpness;
  const T rho = horizontal_range(p, v);
  int i = 0;
  g[i++] = rho - p.min_range_m;
  g[i++] = p.max_range_m - rho;
  T c[3];
  camera_coordinates(p, v, c);
  const double th = o.frustum_margin * p.tan_half_hfov, tv = o.frustum_margin * p.tan_half_vfov;
  g[i++] = c[2] - 0.3;
  g[i++] = th * c[2] - c[0];
  g[i++] = th * c[2] + c[0];
  g[i++] = tv * c[2] - c[1];
  g[i++] = tv * c[2] + c[1];
  // Obstacles: the disc stays out of each footprint (plane distances, softmax), and the
  // smallest clearance (softmin) is at least zero.
  T s[64];
  std::vector<T> clearance;
  clearance.reserve(p.obstacles.size());
  for (const auto& poly : p.obstacles) {
    const int n = std::min<int>(static_cast<int>(poly.size()), 64);
    for (int e = 0; e < n; ++e) {
      const Eigen::Vector2d a = poly[e], b = poly[(e + 1) % poly.size()];
      const Eigen::Vector2d edge = (b - a).normalized();
      const Eigen::Vector2d out(edge.y(), -edge.x());  // outward for counter-clockwise
      s[e] = out.x() * (v[0] - a.x()) + out.y() * (v[1] - a.y());
    }
    clearance.push_back(smooth_max(s, n, k) - p.agent_radius_m);
  }
  if (!clearance.empty()) g[i++] = smooth_min(clearance.data(), static_cast<int>(clearance.size()), k);
  // Occluders: a face plane of the box with both ends of the sight line outside it.
  const T eye[3] = {v[0], T(p.camera_height_m), v[1]};
  T to_target[3] = {p.target_center.x() - eye[0], p.target_center.y() - eye[1], p.target_center.z() - eye[2]};
  const T length = sqrt(to_target[0] * to_target[0] + to_target[1] * to_target[1] + to_target[2] * to_target[2]);
  const T end[3] = {p.target_center.x() - p.target_radius_m * to_target[0] / length,
                    p.target_center.y() - p.target_radius_m * to_target[1] / length,
                    p.target_center.z() - p.target_radius_m * to_target[2] / length};
  std::vector<T> separation;
  separation.reserve(p.occluders.size());
  for (const auto& box : p.occluders) {
    T faces[6];
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d n = box.rotation.col(axis);
      const double h = 0.5 * box.size[axis];
      const T le = n.x() * (eye[0] - box.center.x()) + n.y() * (eye[1] - box.center.y()) + n.z() * (eye[2] - box.center.z());
      const T lt = n.x() * (end[0] - box.center.x()) + n.y() * (end[1] - box.center.y()) + n.z() * (end[2] - box.center.z());
      faces[2 * axis] = smooth_min2(T(le - h), T(lt - h), k);
      faces[2 * axis + 1] = smooth_min2(T(-le - h), T(-lt - h), k);
    }
    separation.push_back(smooth_max(faces, 6, k) - o.occlusion_margin_m);
  }
  if (!separation.empty()) g[i++] = smooth_min(separation.data(), static_cast<int>(separation.size()), k);
}

class ViewpointNlp final : public Ipopt::TNLP {
 public:
  ViewpointNlp(const ViewpointProblem& p, const ViewpointOptions& o, const std::array<double, 4>& start,
               const std::array<double, 4>& rect)
      : p_(p), o_(o), start_(start), rect_(rect), m_(constraint_count(p)) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = 4, m = m_, nnz_jac = 4 * m_, nnz_h = 0, style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m, Ipopt::Number* gl,
                       Ipopt::Number* gu) override {
    const double r = p_.agent_radius_m;
    xl[0] = rect_[0] + r, xu[0] = rect_[2] - r;
    xl[1] = rect_[1] + r, xu[1] = rect_[3] - r;
    xl[2] = -4 * kPi, xu[2] = 4 * kPi;
    xl[3] = -30 * kDegree, xu[3] = 60 * kDegree;
    for (int i = 0; i < m; ++i) gl[i] = 0.0, gu[i] = 2e19;
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool init_x, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool, Ipopt::Number*) override {
    if (init_x) std::copy(start_.begin(), start_.end(), x);
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = objective(p_, o_, x);
    return std::isfinite(f);
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* grad) override {
    Jet v[4];
    for (int i = 0; i < 4; ++i) v[i] = Jet(x[i], i);
    const Jet f = objective(p_, o_, v);
    for (int i = 0; i < 4; ++i) grad[i] = f.v[i];
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    constraints(p_, o_, x, g);
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Index, Ipopt::Index* rows,
                  Ipopt::Index* cols, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < 4; ++j) rows[4 * i + j] = i, cols[4 * i + j] = j;
      return true;
    }
    Jet v[4];
    for (int i = 0; i < 4; ++i) v[i] = Jet(x[i], i);
    jets_.resize(m);
    constraints(p_, o_, v, jets_.data());
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < 4; ++j) values[4 * i + j] = jets_[i].v[j];
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index m, const Ipopt::Number*, const Ipopt::Number*,
                         Ipopt::Number obj, const Ipopt::IpoptData* data, Ipopt::IpoptCalculatedQuantities*) override {
    std::copy(x, x + 4, solution_.begin());
    objective_ = obj;
    iterations_ = data != nullptr ? data->iter_count() : 0;
    std::vector<double> g(m);
    constraints(p_, o_, x, g.data());
    violation_ = 0.0;
    for (const double gi : g) violation_ = std::max(violation_, -gi);
  }

  std::array<double, 4> solution_{};
  double objective_ = 0.0, violation_ = 0.0;
  int iterations_ = 0;

 private:
  const ViewpointProblem& p_;
  const ViewpointOptions& o_;
  std::array<double, 4> start_, rect_;
  int m_;
  std::vector<Jet> jets_;
};

}  // namespace

const char* viewpoint_status_name(ViewpointStatus s) {
  switch (s) {
    case ViewpointStatus::kOptimal: return "optimal";
    case ViewpointStatus::kIterationLimit: return "iteration_limit";
    case ViewpointStatus::kInfeasible: return "infeasible";
    case ViewpointStatus::kSolverError: return "solver_error";
  }
  return "?";
}

double viewpoint_objective(const ViewpointProblem& p, const ViewpointOptions& o, const Eigen::Vector4d& v) {
  return objective(p, o, v.data());
}

Eigen::VectorXd viewpoint_constraints(const ViewpointProblem& p, const ViewpointOptions& o, const Eigen::Vector4d& v) {
  Eigen::VectorXd g(constraint_count(p));
  constraints(p, o, v.data(), g.data());
  return g;
}

Eigen::Vector4d viewpoint_gradient(const ViewpointProblem& p, const ViewpointOptions& o, const Eigen::Vector4d& x) {
  Jet v[4];
  for (int i = 0; i < 4; ++i) v[i] = Jet(x[i], i);
  const Jet f = objective(p, o, v);
  return f.v;
}

Eigen::MatrixXd viewpoint_jacobian(const ViewpointProblem& p, const ViewpointOptions& o, const Eigen::Vector4d& x) {
  Jet v[4];
  for (int i = 0; i < 4; ++i) v[i] = Jet(x[i], i);
  std::vector<Jet> g(constraint_count(p));
  constraints(p, o, v, g.data());
  Eigen::MatrixXd J(g.size(), 4);
  for (size_t i = 0; i < g.size(); ++i) J.row(static_cast<Eigen::Index>(i)) = g[i].v.transpose();
  return J;
}

ViewpointSummary optimize_viewpoints(const ViewpointProblem& p, const ViewpointOptions& o) {
  std::vector<std::array<double, 4>> starts;
  for (int k = 0; k < o.starts; ++k) {
    const double a = 2 * kPi * k / o.starts;
    const double sx = p.target_center.x() + p.preferred_range_m * std::sin(a);
    const double sz = p.target_center.z() + p.preferred_range_m * std::cos(a);
    const double yaw = std::atan2(p.target_center.x() - sx, p.target_center.z() - sz);
    const double pitch = std::clamp(std::atan2(p.camera_height_m - p.target_center.y(), p.preferred_range_m),
                                    -30 * kDegree, 60 * kDegree);
    starts.push_back({sx, sz, yaw, pitch});
  }
  return optimize_viewpoints_from(p, o, starts);
}

ViewpointSummary optimize_viewpoints_from(const ViewpointProblem& p, const ViewpointOptions& o,
                                          const std::vector<std::array<double, 4>>& starts) {
  // Debian's Ipopt uses sequential MUMPS, whose global state is not thread-safe (two
  // concurrent solves abort in DMUMPS_LOAD_INIT): solves are serialised.
  static std::mutex ipopt_mutex;
  const std::lock_guard<std::mutex> lock(ipopt_mutex);
  ViewpointSummary summary;
  // One application, made once: creating and initialising one costs more than a solve.
  static Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  static bool initialised = false;
  if (!initialised) {
    app = IpoptApplicationFactory();
    app->Options()->SetIntegerValue("print_level", 0);
    app->Options()->SetStringValue("sb", "yes");  // no banner
    app->Options()->SetStringValue("hessian_approximation", "limited-memory");
    app->Options()->SetNumericValue("bound_relax_factor", 0.0);  // bounds hold exactly
    // A tiny problem: MUMPS' scaling and permutation passes cost more than they save.
    app->Options()->SetIntegerValue("mumps_permuting_scaling", 0);
    app->Options()->SetIntegerValue("mumps_scaling", 0);
    app->Options()->SetStringValue("mu_strategy", "adaptive");
    if (app->Initialize() != Ipopt::Solve_Succeeded) {
      summary.message = "Ipopt failed to initialise";
      return summary;
    }
    initialised = true;
  }
  app->Options()->SetNumericValue("tol", o.tolerance);
  app->Options()->SetIntegerValue("max_iter", o.max_iterations);
  for (const auto& start : starts) {
    const double sx = start[0], sz = start[1];
    // The floor piece holding the start (skip starts off the floor).
    const std::array<double, 4>* rect = nullptr;
    for (const auto& r : p.floor_rects) {
      if (sx > r[0] + p.agent_radius_m && sx < r[2] - p.agent_radius_m && sz > r[1] + p.agent_radius_m &&
          sz < r[3] - p.agent_radius_m) {
        rect = &r;
        break;
      }
    }
    if (rect == nullptr) continue;
    const double pitch = std::clamp(start[3], -30 * kDegree, 60 * kDegree);
    Ipopt::SmartPtr<ViewpointNlp> nlp = new ViewpointNlp(p, o, {sx, sz, start[2], pitch}, *rect);
    const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
    Viewpoint vp;
    switch (status) {
      case Ipopt::Solve_Succeeded:
      case Ipopt::Solved_To_Acceptable_Level:
        vp.status = ViewpointStatus::kOptimal;
        ++summary.optimal;
        break;
      case Ipopt::Maximum_Iterations_Exceeded:
      case Ipopt::Maximum_CpuTime_Exceeded:
        vp.status = ViewpointStatus::kIterationLimit;
        ++summary.iteration_limit;
        break;
      case Ipopt::Infeasible_Problem_Detected:
        vp.status = ViewpointStatus::kInfeasible;
        ++summary.infeasible;
        break;
      default:
        vp.status = ViewpointStatus::kSolverError;
        ++summary.solver_error;
        break;
    }
    vp.x = nlp->solution_[0], vp.z = nlp->solution_[1], vp.yaw_rad = nlp->solution_[2];
    vp.pitch_rad = nlp->solution_[3];
    vp.objective = nlp->objective_;
    vp.max_violation = nlp->violation_;
    vp.iterations = nlp->iterations_;
    summary.solutions.push_back(vp);
  }
  summary.message = std::to_string(summary.solutions.size()) + " starts: " + std::to_string(summary.optimal) +
                    " optimal, " + std::to_string(summary.iteration_limit) + " iteration limit, " +
                    std::to_string(summary.infeasible) + " infeasible, " + std::to_string(summary.solver_error) +
                    " solver error";
  return summary;
}

}  // namespace aos::solvers
