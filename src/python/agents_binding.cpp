// aos._core.Detector and Planner: the shipped learned agent, called on observation dicts
// (docs/python.md, "Learned agent"). They read only what the agent sees: rgb, depth,
// intrinsics, its own pose and camera pose, and the target name.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <string>

#include "src/common/error.h"
#include "src/detect/detector.h"
#include "src/detect/detector_model.h"
#include "src/detect/track_model.h"
#include "src/detect/tracked_stop.h"
#include "src/python/bindings.h"
#include "src/plan/methods.h"
#include "src/plan/planner_model.h"
#include "src/plan/planner_policy.h"

namespace aos::python {

namespace py = pybind11;

namespace {

template <typename T>
using Contiguous = py::array_t<T, py::array::c_style>;

// Views of an observation dict's arrays (kept alive by `keep`) as a sim::Observation.
struct ObservationView {
  Contiguous<std::uint8_t> rgb;
  Contiguous<float> depth;
  sim::Observation o;
  sim::Category target = sim::Category::kBox;
};

template <typename T>
Contiguous<T> field_array(const py::dict& d, const char* key) {
  if (!d.contains(key)) throw InputError(std::string("observation: field '") + key + "': missing");
  auto a = Contiguous<T>::ensure(d[key]);
  if (!a) throw InputError(std::string("observation: field '") + key + "': not a numeric array");
  return a;
}

ObservationView view_of(const py::dict& d) {
  ObservationView v;
  v.rgb = field_array<std::uint8_t>(d, "rgb");
  v.depth = field_array<float>(d, "depth");
  if (v.rgb.ndim() != 3 || v.rgb.shape(2) != 3) throw InputError("observation: field 'rgb': expected shape (H, W, 3)");
  const int h = static_cast<int>(v.rgb.shape(0)), w = static_cast<int>(v.rgb.shape(1));
  if (v.depth.ndim() != 2 || v.depth.shape(0) != h || v.depth.shape(1) != w) {
    throw InputError("observation: field 'depth': expected shape (" + std::to_string(h) + ", " + std::to_string(w) + ")");
  }
  const auto k = field_array<double>(d, "intrinsics");
  if (k.ndim() != 2 || k.shape(0) != 3 || k.shape(1) != 3 || !(k.at(0, 0) > 0.0)) {
    throw InputError("observation: field 'intrinsics': expected a 3 x 3 K with fx > 0");
  }
  const auto pose = field_array<double>(d, "pose");
  if (pose.ndim() != 1 || pose.shape(0) != 4) throw InputError("observation: field 'pose': expected [x, z, yaw_deg, horizon_deg]");
  const auto x = field_array<double>(d, "camera_pose");
  if (x.ndim() != 2 || x.shape(0) != 4 || x.shape(1) != 4) throw InputError("observation: field 'camera_pose': expected 4 x 4");
  if (!d.contains("target")) throw InputError("observation: field 'target': missing");
  const std::string name = py::str(d["target"]);
  const auto target = sim::target_category(name);
  if (!target) throw InputError("observation: field 'target': unknown category '" + name + "'");
  v.target = *target;
  v.o.width = w, v.o.height = h;
  v.o.rgb = std::span<const std::uint8_t>(v.rgb.data(), static_cast<size_t>(3 * w * h));
  v.o.depth = std::span<const float>(v.depth.data(), static_cast<size_t>(w * h));
  v.o.intrinsics.width = w, v.o.intrinsics.height = h;
  v.o.intrinsics.hfov_deg = 2.0 * std::atan(0.5 * w / k.at(0, 0)) * 180.0 / M_PI;
  v.o.pose = sim::AgentPose{pose.at(0), pose.at(1), pose.at(2), static_cast<int>(std::lround(pose.at(3)))};
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) v.o.X_WC.matrix()(i, j) = x.at(i, j);
  }
  return v;
}

class Detector {
 public:
  explicit Detector(const std::string& model_path)
      : model_(std::make_shared<const detect::DetectorModel>(detect::read_detector_model(model_path))),
        detector_(model_) {}

  // (box or None, p(target), predicted IoU)
  py::tuple detect(const py::dict& observation) {
    const ObservationView v = view_of(observation);
    std::optional<detect::Detection> d;
    {
      py::gil_scoped_release release;
      d = detector_.detect(v.o, v.target);
    }
    if (!d) return py::make_tuple(py::none(), 0.0, 0.0);
    return py::make_tuple(box_array(d->box), d->probability, d->confidence);
  }
  std::shared_ptr<const detect::DetectorModel> model() const { return model_; }

 private:
  std::shared_ptr<const detect::DetectorModel> model_;
  detect::ObjectDetector detector_;
};

// The tracked stop: the detector's frames fused into target tracks (docs/detector.md).
class Tracker {
 public:
  Tracker(const std::string& detector_path, const std::string& track_path) {
    auto model = std::make_shared<const detect::DetectorModel>(detect::read_detector_model(detector_path));
    auto track = std::make_shared<const detect::TrackModel>(detect::read_track_model(track_path));
    detect::check_track_detector(*track, track_path, plan::file_hash(detector_path), detector_path);
    detector_ = std::make_shared<detect::ObjectDetector>(model);
    tracked_ = std::make_unique<detect::TrackedTarget>(detector_, track);
  }
  void begin(const std::string& target) {
    const auto c = sim::target_category(target);
    if (!c) throw InputError("target: unknown category '" + target + "'");
    tracked_->begin(*c);
    t_ = 0, begun_ = true;
  }
  // (box or None, predicted IoU) of the best track after this frame.
  py::tuple update(const py::dict& observation) {
    if (!begun_) throw InputError("Tracker.update: call begin(target) first");
    const ObservationView v = view_of(observation);
    if (v.target != tracked_->target()) {
      throw InputError("observation: field 'target': " + std::string(sim::category_name(v.target)) +
                       ", but the tracker began on " + std::string(sim::category_name(tracked_->target())));
    }
    {
      py::gil_scoped_release release;
      detector_->analyse(v.o);
      tracked_->update(v.o, ++t_);
    }
    const auto& best = tracked_->best();
    if (!best) return py::make_tuple(py::none(), 0.0);
    return py::make_tuple(box_array(best->box), best->confidence);
  }
  double stop_threshold() const { return tracked_->model().stop_threshold; }
  py::list tracks() const {
    py::list out;
    const detect::TargetTracker& tracker = tracked_->tracker();
    for (int i = 0; i < tracker.track_count(); ++i) {
      const detect::Track& t = tracker.track(i);
      py::dict d;
      d["box"] = box_array(t.box);
      d["confidence"] = tracked_->confidences()[static_cast<size_t>(i)];
      d["views"] = t.view_total, d["misses"] = t.misses, d["log_odds"] = t.log_odds;
      d["angular_spread"] = t.angular_spread, d["agreement"] = t.agreement;
      d["first_step"] = t.first_step, d["last_step"] = t.last_step, d["seen_now"] = t.seen_now;
      const detect::TrackFeatures x = tracker.features(i, tracked_->target());
      d["features"] = std::vector<float>(x.data(), x.data() + x.size());
      out.append(d);
    }
    return out;
  }

 private:
  std::shared_ptr<detect::ObjectDetector> detector_;
  std::unique_ptr<detect::TrackedTarget> tracked_;
  int t_ = 0;
  bool begun_ = false;
};

class Planner {
 public:
  Planner(const std::string& planner_path, const std::string& detector_path, bool greedy) {
    auto planner = std::make_shared<const plan::PlannerModel>(plan::load_planner_model(planner_path));
    const std::string hash = plan::file_hash(detector_path);
    if (planner->detector_model_hash != hash) {
      throw InputError(planner_path + ": field 'detector_model_hash': " + planner->detector_model_hash + ", but " +
                       detector_path + " hashes to " + hash + " (the planner's features come from its detector)");
    }
    auto detector = std::make_shared<const detect::DetectorModel>(detect::read_detector_model(detector_path));
    stop_action_ = planner->stop_action;
    policy_ = std::make_unique<plan::PlannerPolicy>(planner, detector, plan::ActionChoice{greedy});
  }
  void begin_episode(std::uint64_t seed) {
    policy_->begin_episode("", seed);
    t_ = 0;
  }
  int act(const py::dict& observation) {
    const ObservationView v = view_of(observation);
    py::gil_scoped_release release;
    ++t_;
    if (stop_action_ && policy_->stop(v.o, v.target, t_)) return sim::kActionCount;  // Stop
    return static_cast<int>(policy_->act(v.o, v.target, t_));
  }
  bool stop_action() const { return stop_action_; }

 private:
  std::unique_ptr<plan::PlannerPolicy> policy_;
  bool stop_action_ = false;
  int t_ = 0;
};

}  // namespace

void bind_agents(py::module_& m) {
  m.def(
      "methods",
      [] {
        py::list out;
        for (const plan::Method& method : plan::methods()) {
          py::dict d;
          d["name"] = method.name, d["row"] = method.row, d["description"] = method.description;
          d["policy"] = method.policy, d["detector"] = method.detector, d["stop"] = method.stop;
          d["planner_model"] = method.planner_model.empty() ? py::object(py::none()) : py::str(method.planner_model);
          d["config"] = method.config.empty() ? py::object(py::none()) : py::str(method.config);
          d["same_as"] = method.same_as.empty() ? py::object(py::none()) : py::str(method.same_as);
          out.append(d);
        }
        return out;
      },
      "Every named method of aos_eval --method: name, row, description, policy, detector, stop, planner_model "
      "(relative to the models folder), config, same_as.");
  py::class_<Detector>(m, "Detector")
      .def(py::init<const std::string&>(), py::arg("model") = "models/detector.json")
      .def("detect", &Detector::detect, py::arg("observation"),
           "(box or None, p(target), the stop controller's predicted IoU) for the observation's target.");
  py::class_<Tracker>(m, "Tracker")
      .def(py::init<const std::string&, const std::string&>(), py::arg("detector_model") = "models/detector.json",
           py::arg("track_model") = "models/track.json")
      .def("begin", &Tracker::begin, py::arg("target"), "Forgets every track: call at each search's start.")
      .def("update", &Tracker::update, py::arg("observation"),
           "Adds the frame: (the best track's fused box or None, its predicted IoU).")
      .def("tracks", &Tracker::tracks,
           "The live tracks: box, confidence, views, misses, log_odds, angular_spread, agreement, first_step, "
           "last_step, seen_now and the controller's features.")
      .def_property_readonly("stop_threshold", &Tracker::stop_threshold,
                             "Stop when update's predicted IoU exceeds this (the track model's, chosen on val).");
  py::class_<Planner>(m, "Planner")
      .def(py::init<const std::string&, const std::string&, bool>(), py::arg("model") = "models/planner.bin",
           py::arg("detector_model") = "models/detector.json", py::arg("greedy") = false)
      .def_static(
          "from_method",
          [](const std::string& name, const std::string& models, bool greedy) {
            const plan::Method& method = plan::find_method(name);
            if (method.planner_model.empty()) {
              throw InputError("method '" + name + "' has no planner (policy " + method.policy + ")");
            }
            const plan::AgentFiles files = plan::method_files(method, models);
            return std::make_unique<Planner>(files.planner_model.string(), files.detector_model.string(), greedy);
          },
          py::arg("method"), py::arg("models") = "models", py::arg("greedy") = false,
          "The planner of a named method (aos.methods(); aos_eval --method), from the models folder.")
      .def("begin_episode", &Planner::begin_episode, py::arg("seed") = 0)
      .def("act", &Planner::act, py::arg("observation"),
           "The next action index (8 = Stop for a planner trained with a stop action).")
      .def_property_readonly("stop_action", &Planner::stop_action);
}

}  // namespace aos::python
