// aos._core.SimulatorBatch: N simulators stepped on a pool of worker threads with the GIL
// released, each writing its frame into one slot of batch buffers (N, H, W, 3) uint8 and
// (N, H, W) float32 that NumPy views without copying (the renderer draws into them) (docs/python.md, "aos.VectorEnv").
// Every sub-environment is independent, so the frames do not depend on the thread count.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <span>
#include <thread>
#include <vector>

#include "src/common/error.h"
#include "src/python/bindings.h"
#include "src/sim/env.h"

namespace aos::python {

namespace py = pybind11;

namespace {

// Threads that wait for a batch of items and run work(i) for each, items claimed in
// order from a shared counter; the caller's thread works too.
class WorkerPool {
 public:
  explicit WorkerPool(int threads) {
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { loop(); });
  }
  ~WorkerPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }
  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Runs work(i) for i in [0, n); rethrows the first exception after every item is done.
  void run(int n, const std::function<void(int)>& work) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      work_ = &work, n_ = n, next_ = 0, pending_ = n, error_ = nullptr;
      ++generation_;
    }
    wake_.notify_all();
    drain();
    // The last items are still being drawn by other threads: spin briefly before sleeping,
    // as the workers do, since waking from a condition variable costs tens of microseconds
    // on a virtual machine, twice a step.
    const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(2000);
    while (pending_.load(std::memory_order_acquire) != 0 && std::chrono::steady_clock::now() < until) {
      std::this_thread::yield();
    }
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_.load() == 0; });
    work_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void loop() {
    std::uint64_t seen = 0;
    for (;;) {
      // Steps come back to back: spin briefly before sleeping, so that a worker does not
      // pay the wake-up latency of a condition variable (tens of microseconds) per step.
      const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(300);
      while (generation_.load(std::memory_order_acquire) == seen && !stopping_.load(std::memory_order_acquire) &&
             std::chrono::steady_clock::now() < until) {
        std::this_thread::yield();
      }
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stopping_.load() || generation_.load() != seen; });
        if (stopping_) return;
        seen = generation_.load();
      }
      drain();
    }
  }
  void drain() {
    for (;;) {
      int i;
      const std::function<void(int)>* work;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (work_ == nullptr || next_ >= n_) return;
        i = next_++;
        work = work_;
      }
      std::exception_ptr error;
      try {
        (*work)(i);
      } catch (...) {
        error = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mutex_);
      if (error && !error_) error_ = error;
      if (--pending_ == 0) done_.notify_all();
    }
  }

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* work_ = nullptr;
  int n_ = 0, next_ = 0;
  std::atomic<int> pending_{0};  // written under mutex_, read by run()'s spin without it
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<bool> stopping_{false};
  std::exception_ptr error_;
};

class SimulatorBatch {
 public:
  SimulatorBatch(int n, int width, int height, double hfov_deg, int threads, bool ground_truth, int world)
      : n_(n), width_(width), height_(height), ground_truth_(ground_truth), world_(sim::world_defaults(world)) {
    if (n < 1 || n > 4096) throw InputError("num_envs: must be in 1..4096, got " + std::to_string(n));
    if (width < 8 || height < 8 || width > 4096 || height > 4096) {
      throw InputError("width/height must be in 8..4096, got " + std::to_string(width) + "x" + std::to_string(height));
    }
    if (!(hfov_deg > 0.0 && hfov_deg < 180.0)) throw InputError("hfov_deg must be in (0, 180)");
    if (threads < 1 || threads > 256) throw InputError("threads: must be in 1..256, got " + std::to_string(threads));
    sim::EnvOptions options;
    options.camera.width = width, options.camera.height = height, options.camera.hfov_deg = hfov_deg;
    const size_t pixels = static_cast<size_t>(width) * height;
    rgb_.assign(n * pixels * 3, 0);
    depth_.assign(n * pixels, 0.0f);
    if (ground_truth) instance_.assign(n * pixels, 0);
    // Each sub-environment draws straight into its slot of the batch buffers.
    for (int i = 0; i < n; ++i) {
      envs_.push_back(std::make_unique<sim::Env>(options));
      envs_.back()->bind_frame(std::span(rgb_).subspan(i * pixels * 3, pixels * 3),
                               std::span(depth_).subspan(i * pixels, pixels),
                               ground_truth ? std::span(instance_).subspan(i * pixels, pixels)
                                            : std::span<std::uint16_t>{});
    }
    poses_.resize(n), camera_poses_.resize(n, Eigen::Isometry3d::Identity());
    targets_.resize(n, sim::Category::kBox);
    ready_.assign(n, 0);
    draw_.assign(n, 0);
    actions_.assign(n, -1);
    pool_ = std::make_unique<WorkerPool>(threads);
    parts_.reserve(static_cast<size_t>(n) * ((height + sim::Renderer::kRowsPerBlock - 1) / sim::Renderer::kRowsPerBlock));
  }

  int size() const { return n_; }
  // 3x3 K, the same for every sub-environment.
  py::array_t<double> intrinsics() const { return intrinsics_array(envs_[0]->options().camera); }
  int threads() const { return pool_->threads(); }

  // Resets sub-environments which[k] to (rooms[k], seeds[k], targets[k], starts[k]).
  void reset(const std::vector<int>& which, const std::vector<int>& rooms, const std::vector<std::uint64_t>& seeds,
             const std::vector<std::string>& targets, const std::vector<std::optional<sim::AgentPose>>& starts) {
    const size_t k = which.size();
    if (rooms.size() != k || seeds.size() != k || targets.size() != k || starts.size() != k) {
      throw InputError("reset: which, rooms, seeds, targets and starts must have the same length");
    }
    std::vector<sim::SceneSpec> specs(k);
    for (size_t j = 0; j < k; ++j) {
      if (which[j] < 0 || which[j] >= n_) throw InputError("reset: index " + std::to_string(which[j]) + " out of range");
      const auto category = sim::target_category(targets[j]);
      if (!category) throw InputError("target: unknown category '" + targets[j] + "'");
      if (rooms[j] < 1 || rooms[j] > 30) throw InputError("room: must be in 1..30, got " + std::to_string(rooms[j]));
      specs[j] = sim::SceneSpec{rooms[j], seeds[j], *category, world_};
    }
    py::gil_scoped_release release;
    pool_->run(static_cast<int>(k), [&](int j) {
      const int i = which[j];
      keep(i, envs_[i]->reset(specs[j], starts[j]));
      targets_[i] = specs[j].target;
      ready_[i] = 1;
    });
  }

  // Steps sub-environment i with actions[i] (0..7) unless skip[i] (it is then left as it
  // is); (success, collided, failed) as (N,) bool arrays, False where skipped.
  py::tuple step(const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& actions,
                 const py::array_t<bool, py::array::c_style | py::array::forcecast>& skip) {
    if (actions.ndim() != 1 || actions.shape(0) != n_) {
      throw InputError("actions: expected shape (" + std::to_string(n_) + ",)");
    }
    if (skip.ndim() != 1 || skip.shape(0) != n_) throw InputError("skip: expected shape (" + std::to_string(n_) + ",)");
    std::vector<std::int64_t>& a = actions_;
    for (int i = 0; i < n_; ++i) {
      const std::int64_t action = actions.data()[i];
      if (action < 0 || action >= sim::kActionCount) {
        throw InputError("actions[" + std::to_string(i) + "]: must be 0..7, got " + std::to_string(action));
      }
      a[i] = skip.data()[i] ? -1 : action;
      if (a[i] >= 0 && !ready_[i]) throw InputError("step: sub-environment " + std::to_string(i) + " was never reset");
    }
    py::array_t<bool> success(n_), collided(n_), failed(n_);
    {
      py::gil_scoped_release release;
      // Two phases, so that a step is not as slow as its slowest frame: apply the actions
      // and prepare the frames (one item per sub-environment); then draw the frames that
      // must be drawn (a refused move draws nothing) straight into their slots, one block
      // of rows an item, claimed in order by whichever thread is free. A block costs little
      // more drawn alone (the renderer bins the triangles by block), and such fine items
      // keep every thread busy to the end even when the cores run at different speeds.
      pool_->run(n_, [&](int i) { draw_[i] = a[i] >= 0 && envs_[i]->begin_step(static_cast<sim::Action>(a[i])); });
      parts_.clear();
      for (int i = 0; i < n_; ++i) {
        if (!draw_[i]) continue;
        const int blocks = envs_[i]->frame_blocks();
        for (int b = 0; b < blocks; ++b) parts_.push_back({i, b, blocks});
      }
      pool_->run(static_cast<int>(parts_.size()), [&](int k) {
        const Part& part = parts_[k];
        envs_[part.env]->draw_part(part.part, part.parts);
      });
    }
    for (int i = 0; i < n_; ++i) {
      const sim::StepResult r = a[i] >= 0 ? envs_[i]->finish_step() : sim::StepResult{};
      if (a[i] >= 0) poses_[i] = r.observation.pose, camera_poses_[i] = r.observation.X_WC;
      success.mutable_at(i) = a[i] >= 0 && r.success;
      collided.mutable_at(i) = a[i] >= 0 && r.collided;
      failed.mutable_at(i) = a[i] >= 0 && r.failed;
    }
    return py::make_tuple(success, collided, failed);
  }

  py::array rgb(py::object self) const {
    return view(py::dtype::of<std::uint8_t>(), {n_, height_, width_, 3},
                {static_cast<py::ssize_t>(height_) * width_ * 3, width_ * 3, 3, 1}, rgb_.data(), self);
  }
  py::array depth(py::object self) const {
    const py::ssize_t f = sizeof(float);
    return view(py::dtype::of<float>(), {n_, height_, width_}, {f * height_ * width_, f * width_, f}, depth_.data(),
                self);
  }
  py::array instance(py::object self) const {
    if (!ground_truth_) throw InputError("instance: the batch was made without ground_truth");
    const py::ssize_t u = sizeof(std::uint16_t);
    return view(py::dtype::of<std::uint16_t>(), {n_, height_, width_}, {u * height_ * width_, u * width_, u},
                instance_.data(), self);
  }
  py::array_t<double> poses() const {
    py::array_t<double> out({n_, 4});
    auto m = out.mutable_unchecked<2>();
    for (int i = 0; i < n_; ++i) {
      m(i, 0) = poses_[i].x, m(i, 1) = poses_[i].z, m(i, 2) = poses_[i].yaw_deg, m(i, 3) = poses_[i].horizon_deg;
    }
    return out;
  }
  py::array_t<double> camera_poses() const {
    py::array_t<double> out({n_, 4, 4});
    auto m = out.mutable_unchecked<3>();
    for (int i = 0; i < n_; ++i) {
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) m(i, r, c) = camera_poses_[i].matrix()(r, c);
      }
    }
    return out;
  }
  std::vector<std::string> targets() const {
    std::vector<std::string> out;
    for (const sim::Category c : targets_) out.emplace_back(sim::category_name(c));
    return out;
  }
  // Ground truth, for rewards and labels: (N, 7) cx, cy, cz, sx, sy, sz, yaw.
  py::array_t<double> target_boxes() const {
    py::array_t<double> out({n_, 7});
    auto m = out.mutable_unchecked<2>();
    for (int i = 0; i < n_; ++i) {
      if (!ready_[i]) throw InputError("target_boxes: sub-environment " + std::to_string(i) + " was never reset");
      const py::array_t<double> b = box_array(sim::EnvGroundTruth::target(*envs_[i]).box);
      for (int k = 0; k < 7; ++k) m(i, k) = b.at(k);
    }
    return out;
  }

 private:
  static py::array view(const py::dtype& dtype, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides,
                        const void* data, py::object owner) {
    py::array a(dtype, shape, strides, data, owner);
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;  // read-only
    return a;
  }

  // Keeps a sub-environment's pose (its frame is already in its slots).
  void keep(int i, const sim::Observation& o) {
    poses_[i] = o.pose;
    camera_poses_[i] = o.X_WC;
  }

  int n_, width_, height_;
  bool ground_truth_;
  sim::WorldOptions world_;
  std::vector<std::unique_ptr<sim::Env>> envs_;
  std::vector<std::uint8_t> rgb_;
  std::vector<float> depth_;
  std::vector<std::uint16_t> instance_;
  std::vector<sim::AgentPose> poses_;
  std::vector<Eigen::Isometry3d> camera_poses_;
  std::vector<sim::Category> targets_;
  std::vector<char> ready_;
  std::unique_ptr<WorkerPool> pool_;
  // The items the pool draws this step's frames in (reused):
  // part `part` of `parts` of a frame (Renderer::draw_part).
  struct Part {
    int env, part, parts;
  };
  std::vector<Part> parts_;
  std::vector<char> draw_;
  std::vector<std::int64_t> actions_;  // this step's actions, -1 where skipped (reused)
};

}  // namespace

void bind_vector(py::module_& m) {
  py::class_<SimulatorBatch>(m, "SimulatorBatch")
      .def(py::init<int, int, int, double, int, bool, int>(), py::arg("num_envs"), py::arg("width") = 300,
           py::arg("height") = 300, py::arg("hfov_deg") = 90.0, py::arg("threads") = 1,
           py::arg("ground_truth") = false, py::arg("world") = 1)
      .def("reset", &SimulatorBatch::reset, py::arg("which"), py::arg("rooms"), py::arg("seeds"), py::arg("targets"),
           py::arg("starts"))
      .def("step", &SimulatorBatch::step, py::arg("actions"), py::arg("skip"))
      .def("rgb", [](py::object self) { return self.cast<const SimulatorBatch&>().rgb(self); })
      .def("depth", [](py::object self) { return self.cast<const SimulatorBatch&>().depth(self); })
      .def("instance", [](py::object self) { return self.cast<const SimulatorBatch&>().instance(self); })
      .def("intrinsics", &SimulatorBatch::intrinsics)
      .def("poses", &SimulatorBatch::poses)
      .def("camera_poses", &SimulatorBatch::camera_poses)
      .def("targets", &SimulatorBatch::targets)
      .def("target_boxes", &SimulatorBatch::target_boxes)
      .def_property_readonly("num_envs", &SimulatorBatch::size)
      .def_property_readonly("threads", &SimulatorBatch::threads);
}

}  // namespace aos::python
