# The Python package `aos` (docs/python.md): the native module aos._core and the pure
# Python layer aos/__init__.py, laid out in build/python/aos so that
# PYTHONPATH=build/python imports it; `cmake --install` puts it in AOS_PYTHON_INSTALL_DIR.
# NO_EXTRAS: no link-time optimisation (a serial LTO link of the whole library costs
# minutes and buys nothing measurable: the time is in the C++ calls).
pybind11_add_module(aos_python MODULE NO_EXTRAS
  agents_binding.cpp
  benchmark_binding.cpp
  geometry_binding.cpp
  module.cpp
  simulator_binding.cpp
  vector_binding.cpp
)
set_target_properties(aos_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/aos
                                            CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(aos_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_python PRIVATE aos_plan aos_detect aos_benchmark aos_warnings)
add_custom_command(TARGET aos_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/aos/__init__.py
          ${PROJECT_BINARY_DIR}/python/aos/__init__.py)

set(AOS_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where cmake --install puts the aos package (relative to the install prefix)")
install(TARGETS aos_python LIBRARY DESTINATION ${AOS_PYTHON_INSTALL_DIR}/aos)
install(FILES aos/__init__.py DESTINATION ${AOS_PYTHON_INSTALL_DIR}/aos)
