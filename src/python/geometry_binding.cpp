// aos._core.iou and the box conversions (docs/python.md, "Boxes and IoU").
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <string>
#include <vector>

#include "geometry/box_iou.h"
#include "src/common/error.h"
#include "src/python/bindings.h"

namespace aos::python {

namespace py = pybind11;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

geometry::OrientedBox box_from_row(const double* v, int width, const std::string& what) {
  try {
    if (width == 7) return geometry::box_from_yaw({v[0], v[1], v[2]}, {v[3], v[4], v[5]}, v[6]);
    if (width == 10) return geometry::box_from_quaternion({v[0], v[1], v[2]}, {v[3], v[4], v[5]}, {v[6], v[7], v[8], v[9]});
    std::array<Eigen::Vector3d, 8> corners;
    for (int k = 0; k < 8; ++k) corners[static_cast<size_t>(k)] = Eigen::Vector3d(v[3 * k], v[3 * k + 1], v[3 * k + 2]);
    return geometry::box_from_corners(corners);
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  }
}

// Boxes of an array: (7,), (10,), (8, 3) for one; (N, 7), (N, 10), (N, 8, 3) for N.
struct BoxBatch {
  std::vector<geometry::OrientedBox> boxes;
  bool single = false;
};

BoxBatch boxes_of(const py::handle& values, const std::string& what) {
  const Array a = Array::ensure(values);
  if (!a) throw InputError(what + ": not an array of numbers");
  const auto nd = a.ndim();
  BoxBatch batch;
  int width = 0;
  py::ssize_t count = 0;
  if (nd == 1 && (a.shape(0) == 7 || a.shape(0) == 10)) {
    batch.single = true, count = 1, width = static_cast<int>(a.shape(0));
  } else if (nd == 2 && a.shape(0) == 8 && a.shape(1) == 3) {
    batch.single = true, count = 1, width = 24;
  } else if (nd == 2 && (a.shape(1) == 7 || a.shape(1) == 10)) {
    count = a.shape(0), width = static_cast<int>(a.shape(1));
  } else if (nd == 3 && a.shape(1) == 8 && a.shape(2) == 3) {
    count = a.shape(0), width = 24;
  } else {
    std::string shape = "(";
    for (py::ssize_t d = 0; d < nd; ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
    throw InputError(what + ": expected shape (7,), (10,) or (8, 3), or N of them, got " + shape + (nd == 1 ? ",)" : ")"));
  }
  const double* data = a.data();
  batch.boxes.reserve(static_cast<size_t>(count));
  for (py::ssize_t i = 0; i < count; ++i) {
    batch.boxes.push_back(
        box_from_row(data + i * width, width, batch.single ? what : what + "[" + std::to_string(i) + "]"));
  }
  return batch;
}

}  // namespace

py::array_t<double> box_array(const geometry::OrientedBox& box) {
  py::array_t<double> out(7);
  auto v = out.mutable_unchecked<1>();
  for (int i = 0; i < 3; ++i) v(i) = box.center[i], v(3 + i) = box.size[i];
  v(6) = std::atan2(box.rotation(0, 2), box.rotation(0, 0));  // R_y(yaw) = [[c, 0, s], ...]
  return out;
}

geometry::OrientedBox box_from_array(const py::handle& values, const std::string& what) {
  BoxBatch b = boxes_of(values, what);
  if (!b.single) throw InputError(what + ": expected one box, got an array of " + std::to_string(b.boxes.size()));
  return b.boxes.front();
}

void bind_geometry(py::module_& m) {
  m.def(
      "iou",
      [](const py::handle& a, const py::handle& b, const std::string& method) -> py::object {
        if (method != "exact" && method != "fast") {
          throw InputError("method: must be 'exact' or 'fast', got '" + method + "'");
        }
        const BoxBatch boxes_a = boxes_of(a, "box_a"), boxes_b = boxes_of(b, "box_b");
        const size_t n = std::max(boxes_a.boxes.size(), boxes_b.boxes.size());
        if (boxes_a.boxes.size() != boxes_b.boxes.size() && boxes_a.boxes.size() != 1 && boxes_b.boxes.size() != 1) {
          throw InputError("box_a, box_b: " + std::to_string(boxes_a.boxes.size()) + " and " +
                           std::to_string(boxes_b.boxes.size()) + " boxes (equal counts, or one against many)");
        }
        const auto how = method == "exact" ? geometry::IouMethod::kExact : geometry::IouMethod::kFast;
        py::array_t<double> out(static_cast<py::ssize_t>(n));
        double* o = out.mutable_data();
        {
          py::gil_scoped_release release;
          for (size_t i = 0; i < n; ++i) {
            const auto& x = boxes_a.boxes[boxes_a.boxes.size() == 1 ? 0 : i];
            const auto& y = boxes_b.boxes[boxes_b.boxes.size() == 1 ? 0 : i];
            o[i] = geometry::box_iou(x, y, how).iou;
          }
        }
        if (boxes_a.single && boxes_b.single) return py::float_(o[0]);
        return out;
      },
      py::arg("box_a"), py::arg("box_b"), py::arg("method") = "exact",
      "IoU of two boxes or of N pairs (one box against many is broadcast).");
  m.def(
      "box_corners",
      [](const py::handle& box) {
        const auto corners = box_from_array(box, "box").corners();
        py::array_t<double> out({8, 3});
        auto v = out.mutable_unchecked<2>();
        for (int k = 0; k < 8; ++k) {
          for (int i = 0; i < 3; ++i) v(k, i) = corners[static_cast<size_t>(k)][i];
        }
        return out;
      },
      py::arg("box"), "The 8 corners in pytorch3d's box3d_overlap order.");
}

}  // namespace aos::python
