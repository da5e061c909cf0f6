#pragma once
// The pieces of the aos._core module (src/python/module.cpp), one file each. Private to
// src/python/.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "geometry/oriented_box.h"
#include "src/sim/env.h"

namespace aos::python {

void bind_simulator(pybind11::module_& m);
void bind_geometry(pybind11::module_& m);
void bind_benchmark(pybind11::module_& m);
void bind_agents(pybind11::module_& m);
void bind_vector(pybind11::module_& m);

/// The C++ Env of an aos._core.Simulator (for the learned agents' observations).
const sim::Env& simulator_env(const pybind11::object& simulator);

/// The 3 x 3 K of a camera (fx = fy, principal point at the image centre).
pybind11::array_t<double> intrinsics_array(const geometry::PinholeCamera& camera);
/// A yaw box as the 7 floats cx, cy, cz, sx, sy, sz, yaw (aos_iou's --a form).
pybind11::array_t<double> box_array(const geometry::OrientedBox& box);
/// A box from 7 (yaw), 10 (quaternion w, x, y, z) or 8 x 3 (corners) floats.
/// @throws InputError "WHAT: problem".
geometry::OrientedBox box_from_array(const pybind11::handle& values, const std::string& what);

}  // namespace aos::python
