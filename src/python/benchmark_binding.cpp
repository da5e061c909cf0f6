// aos._core.Benchmark, Sample and metrics (docs/python.md, "Benchmark and metrics").
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <string>
#include <vector>

#include "src/benchmark/episode_log.h"
#include "src/benchmark/sample.h"
#include "src/common/error.h"
#include "src/common/text_file.h"
#include "src/python/bindings.h"

namespace aos::python {

namespace py = pybind11;

namespace {

struct BenchmarkFolder {
  std::filesystem::path dir;
  benchmark::Manifest manifest;
  std::vector<benchmark::Sample> samples;
};

BenchmarkFolder open_benchmark(const std::filesystem::path& dir) {
  BenchmarkFolder b;
  b.dir = dir;
  b.samples = benchmark::read_samples(dir / "samples.jsonl");
  const std::filesystem::path manifest = dir / "manifest.json";
  b.manifest = benchmark::parse_manifest(read_text_file(manifest), manifest.string());
  return b;
}

py::dict metric_dict(const benchmark::Metrics& m) {
  py::dict d;
  d["episodes"] = m.episodes;
  auto put = [&](const char* name, const benchmark::MetricValue& v) {
    d[name] = v.value;
    d[(std::string(name) + "_ci").c_str()] = py::make_tuple(v.ci_low, v.ci_high);
  };
  put("R", m.recall), put("MIoU", m.miou), put("MEL", m.mel), put("SPL", m.spl), put("stop_error_rate", m.stop_error_rate);
  return d;
}

}  // namespace

void bind_benchmark(py::module_& m) {
  using benchmark::Sample;
  py::class_<Sample>(m, "Sample")
      .def_readonly("id", &Sample::id)
      .def_readonly("split", &Sample::split)
      .def_readonly("room", &Sample::room)
      .def_readonly("seed", &Sample::seed)
      .def_property_readonly("target", [](const Sample& s) { return std::string(sim::category_name(s.target)); })
      .def_readonly("start", &Sample::start)
      .def_readonly("difficulty", &Sample::difficulty)
      .def_readonly("oracle_length", &Sample::oracle_length)
      .def_property_readonly("oracle_actions",
                             [](const Sample& s) {
                               std::vector<std::string> names;
                               for (const auto a : s.oracle_actions) names.emplace_back(sim::action_name(a));
                               return names;
                             })
      .def_property_readonly("target_box", [](const Sample& s) { return box_array(s.target_box); },
                             "Ground truth (for labels and evaluation): cx, cy, cz, sx, sy, sz, yaw.")
      .def("__repr__", [](const Sample& s) {
        return "Sample('" + s.id + "', room " + std::to_string(s.room) + ", " + std::string(sim::category_name(s.target)) +
               ", " + s.difficulty + ", oracle " + std::to_string(s.oracle_length) + ")";
      });

  py::class_<BenchmarkFolder>(m, "Benchmark")
      .def(py::init(&open_benchmark), py::arg("dir"))
      .def_property_readonly("dir", [](const BenchmarkFolder& b) { return b.dir; })
      .def_property_readonly("config_hash", [](const BenchmarkFolder& b) { return b.manifest.config_hash; })
      .def_property_readonly("world", [](const BenchmarkFolder& b) { return b.manifest.world.world; })
      .def("__len__", [](const BenchmarkFolder& b) { return b.samples.size(); })
      .def(
          "__getitem__",
          [](const BenchmarkFolder& b, py::ssize_t i) -> const Sample& {
            const auto n = static_cast<py::ssize_t>(b.samples.size());
            if (i < 0) i += n;
            if (i < 0 || i >= n) throw py::index_error("sample index " + std::to_string(i) + " out of range");
            return b.samples[static_cast<size_t>(i)];
          },
          py::return_value_policy::reference_internal)
      .def(
          "__iter__", [](const BenchmarkFolder& b) { return py::make_iterator(b.samples.begin(), b.samples.end()); },
          py::keep_alive<0, 1>())
      .def(
          "sample",
          [](const BenchmarkFolder& b, const std::string& id) -> const Sample& {
            for (const Sample& s : b.samples) {
              if (s.id == id) return s;
            }
            throw InputError((b.dir / "samples.jsonl").string() + ": no sample '" + id + "'");
          },
          py::arg("id"), py::return_value_policy::reference_internal)
      .def(
          "split",
          [](const BenchmarkFolder& b, const std::string& name) {
            std::vector<Sample> out;
            for (const Sample& s : b.samples) {
              if (s.split == name) out.push_back(s);
            }
            if (out.empty()) throw InputError((b.dir / "samples.jsonl").string() + ": no samples in split '" + name + "'");
            return out;
          },
          py::arg("name"));

  m.def(
      "metrics_of_log",
      [](const std::string& text, const std::string& source, const std::vector<int>& budgets) {
        if (budgets.empty()) throw InputError("budgets: empty");
        for (const int t : budgets) {
          if (t < 1) throw InputError("budgets: must be positive, got " + std::to_string(t));
        }
        std::vector<benchmark::EpisodeRecord> records = benchmark::parse_episode_log(text, source);
        py::dict out;
        {
          py::gil_scoped_release release;
          benchmark::rescore_exact(records);
        }
        for (const int t : budgets) {
          py::dict by_subset;
          for (const std::string& subset : benchmark::report_subsets()) {
            const benchmark::Metrics m = benchmark::compute_metrics(records, t, subset);
            if (m.episodes > 0) by_subset[subset.c_str()] = metric_dict(m);
          }
          out[py::int_(t)] = by_subset;
        }
        return out;
      },
      py::arg("text"), py::arg("source"), py::arg("budgets"));
}

}  // namespace aos::python
