// aos._core.Simulator: the C++ Env behind aos.Env (src/python/aos/__init__.py), with the
// frames exposed as NumPy views of the Env's own buffers (docs/python.md).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>

#include "src/common/error.h"
#include "src/python/bindings.h"
#include "src/sim/env.h"

namespace aos::python {

namespace py = pybind11;

namespace {

// The frame buffers are allocated once per Env (the camera size never changes), so a view
// stays valid memory for the Env's lifetime; its contents change at the next step/reset.
class Simulator {
 public:
  Simulator(int width, int height, double hfov_deg, int world) : world_(sim::world_defaults(world)) {
    if (width < 8 || height < 8 || width > 4096 || height > 4096) {
      throw InputError("width/height must be in 8..4096, got " + std::to_string(width) + "x" + std::to_string(height));
    }
    if (!(hfov_deg > 0.0 && hfov_deg < 180.0)) {
      throw InputError("hfov_deg must be in (0, 180), got " + format_short(hfov_deg));
    }
    sim::EnvOptions options;
    options.camera.width = width, options.camera.height = height, options.camera.hfov_deg = hfov_deg;
    env_ = std::make_unique<sim::Env>(options);
  }

  void reset(int room, std::uint64_t seed, const std::string& target, const std::optional<sim::AgentPose>& start) {
    const auto category = sim::target_category(target);
    if (!category) {
      throw InputError("target: unknown category '" + target +
                       "' (Box, Newspaper, GarbageCan, WateringCan, HousePlant, Statue)");
    }
    if (room < 1 || room > 30) throw InputError("room: must be in 1..30, got " + std::to_string(room));
    py::gil_scoped_release release;
    last_ = env_->reset(sim::SceneSpec{room, seed, *category, world_}, start);
    target_ = *category;
    ready_ = true;
  }

  // (success, collided, failed)
  std::tuple<bool, bool, bool> step(int action) {
    require_ready();
    if (action < 0 || action >= sim::kActionCount) {
      throw InputError("action: must be 0..7 or an action name, got " + std::to_string(action));
    }
    py::gil_scoped_release release;
    const sim::StepResult r = env_->step(static_cast<sim::Action>(action));
    last_ = r.observation;
    return {r.success, r.collided, r.failed};
  }

  // Read-only: the buffers belong to the renderer.
  static py::array read_only(py::array a) {
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return a;
  }

  py::array rgb(py::object self) {
    require_ready();
    const sim::Observation& o = current();
    return read_only(
        py::array(py::dtype::of<std::uint8_t>(), {o.height, o.width, 3}, {o.width * 3, 3, 1}, o.rgb.data(), self));
  }
  py::array depth(py::object self) {
    require_ready();
    const sim::Observation& o = current();
    return read_only(py::array(py::dtype::of<float>(), {o.height, o.width},
                               {o.width * static_cast<py::ssize_t>(sizeof(float)), static_cast<py::ssize_t>(sizeof(float))},
                               o.depth.data(), self));
  }
  py::array instance(py::object self) {
    require_ready();
    const auto ids = sim::EnvGroundTruth::instance_image(*env_);
    const auto& c = env_->options().camera;
    return read_only(py::array(py::dtype::of<std::uint16_t>(), {c.height, c.width},
                               {c.width * static_cast<py::ssize_t>(sizeof(std::uint16_t)),
                                static_cast<py::ssize_t>(sizeof(std::uint16_t))},
                               ids.data(), self));
  }

  sim::AgentPose pose() const {
    require_ready();
    return env_->pose();
  }
  py::array_t<double> intrinsics() const { return intrinsics_array(env_->options().camera); }
  // The camera pose X_WC as a 4x4 matrix.
  py::array_t<double> camera_pose() const {
    require_ready();
    const Eigen::Isometry3d x = current().X_WC;
    py::array_t<double> out({4, 4});
    auto m = out.mutable_unchecked<2>();
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) m(i, j) = x.matrix()(i, j);
    }
    return out;
  }
  std::string target() const {
    require_ready();
    return std::string(sim::category_name(target_));
  }
  geometry::OrientedBox target_box() const {
    require_ready();
    return sim::EnvGroundTruth::target(*env_).box;
  }
  int width() const { return env_->options().camera.width; }
  int height() const { return env_->options().camera.height; }
  const sim::Env& env() const { return *env_; }
  bool ready() const { return ready_; }
  int world() const { return world_.world; }

 private:
  void require_ready() const {
    if (!ready_) throw InputError("the environment has not been reset: call reset() first");
  }
  // The last observation: its spans view the Env's buffers (valid until the next call).
  const sim::Observation& current() const { return last_; }

  sim::WorldOptions world_;
  std::unique_ptr<sim::Env> env_;
  sim::Observation last_;
  sim::Category target_ = sim::Category::kBox;
  bool ready_ = false;
};

}  // namespace

py::array_t<double> intrinsics_array(const geometry::PinholeCamera& c) {
  py::array_t<double> k({3, 3});
  auto m = k.mutable_unchecked<2>();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = 0.0;
  }
  m(0, 0) = m(1, 1) = c.focal_px();
  m(0, 2) = 0.5 * c.width, m(1, 2) = 0.5 * c.height, m(2, 2) = 1.0;
  return k;
}

const sim::Env& simulator_env(const py::object& simulator) { return simulator.cast<const Simulator&>().env(); }

void bind_simulator(py::module_& m) {
  py::class_<sim::AgentPose>(m, "AgentPose")
      .def(py::init([](double x, double z, double yaw_deg, int horizon_deg) {
             return sim::AgentPose{x, z, yaw_deg, horizon_deg};
           }),
           py::arg("x"), py::arg("z"), py::arg("yaw_deg"), py::arg("horizon_deg"))
      .def_readwrite("x", &sim::AgentPose::x)
      .def_readwrite("z", &sim::AgentPose::z)
      .def_readwrite("yaw_deg", &sim::AgentPose::yaw_deg)
      .def_readwrite("horizon_deg", &sim::AgentPose::horizon_deg)
      .def("__repr__", [](const sim::AgentPose& p) {
        return "AgentPose(x=" + format_short(p.x) + ", z=" + format_short(p.z) + ", yaw_deg=" + format_short(p.yaw_deg) +
               ", horizon_deg=" + std::to_string(p.horizon_deg) + ")";
      });

  py::class_<Simulator>(m, "Simulator")
      .def(py::init<int, int, double, int>(), py::arg("width") = 300, py::arg("height") = 300, py::arg("hfov_deg") = 90.0,
           py::arg("world") = 1)
      .def_property_readonly("world", [](const Simulator& s) { return s.world(); })
      .def("reset", &Simulator::reset, py::arg("room"), py::arg("seed"), py::arg("target"),
           py::arg("start") = std::nullopt)
      .def("step", &Simulator::step, py::arg("action"))
      .def("rgb", [](py::object self) { return self.cast<Simulator&>().rgb(self); })
      .def("depth", [](py::object self) { return self.cast<Simulator&>().depth(self); })
      .def("instance", [](py::object self) { return self.cast<Simulator&>().instance(self); })
      .def("pose", &Simulator::pose)
      .def("intrinsics", &Simulator::intrinsics)
      .def("camera_pose", &Simulator::camera_pose)
      .def("target", &Simulator::target)
      .def("target_box_array", [](const Simulator& s) { return box_array(s.target_box()); },
           "Ground truth, for rewards and labels: cx, cy, cz, sx, sy, sz, yaw.")
      .def_property_readonly("width", &Simulator::width)
      .def_property_readonly("height", &Simulator::height)
      .def_property_readonly("ready", &Simulator::ready);

  m.def(
      "parse_start", [](const std::string& text) { return sim::parse_pose_text(text, "start"); }, py::arg("text"));
  m.def(
      "action_index",
      [](const std::string& name) {
        const auto a = sim::action_from_name(name);
        if (!a) {
          throw InputError("action: unknown action '" + name +
                           "' (MoveAhead, MoveBack, MoveLeft, MoveRight, RotateLeft, RotateRight, LookUp, LookDown)");
        }
        return static_cast<int>(*a);
      },
      py::arg("name"));
  py::list names;
  for (int i = 0; i < sim::kActionCount; ++i) names.append(std::string(sim::action_name(static_cast<sim::Action>(i))));
  m.attr("ACTIONS") = py::tuple(names);
  py::list targets;
  for (const sim::Category c : sim::target_categories()) targets.append(std::string(sim::category_name(c)));
  m.attr("TARGETS") = py::tuple(targets);
}

}  // namespace aos::python
