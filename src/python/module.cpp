// The native part of the Python package `aos` (docs/python.md). InputError becomes
// ValueError, or FileNotFoundError for a file that cannot be opened, with the message
// the command-line tools print.
#include <pybind11/pybind11.h>

#include <string_view>

#include "src/common/error.h"
#include "src/python/bindings.h"

PYBIND11_MODULE(_core, m) {
  m.doc() = "AOS: the active object search simulator, benchmark, IoU and metrics (C++ core).";
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const aos::InputError& e) {
      const std::string_view message = e.what();
      if (message.ends_with(": cannot open for reading")) {
        PyErr_SetString(PyExc_FileNotFoundError, e.what());
      } else {
        PyErr_SetString(PyExc_ValueError, e.what());
      }
    }
  });
  aos::python::bind_simulator(m);
  aos::python::bind_geometry(m);
  aos::python::bind_benchmark(m);
  aos::python::bind_agents(m);
  aos::python::bind_vector(m);
}
