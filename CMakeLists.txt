cmake_minimum_required(VERSION 3.25)
project(aos VERSION 0.1.0 LANGUAGES CXX)

# Release unless the user asks otherwise: the benchmarks and the simulator are only
# meaningful optimised, and CGAL warns when configured without it.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(AOS_BUILD_TESTS "Build the GoogleTest suite and the benchmarks" ON)
option(AOS_BUILD_FUZZERS "Build the libFuzzer harnesses (clang only; scripts/run-fuzz)" OFF)
option(AOS_BUILD_PYTHON "Build the Python package aos (pybind11; docs/python.md)" ON)

if(AOS_BUILD_PYTHON)
  # The static libraries end up in a shared module.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  # Debian's interpreter (the one python3-numpy and python3-pytest belong to), not
  # whatever python3 comes first on PATH, unless the user names one.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.6 CONFIG REQUIRED)
endif()

if(AOS_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "AOS_BUILD_FUZZERS needs clang++ (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: "
                        "configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Every translation unit gets coverage instrumentation and both sanitizers, so that the
  # readers' own branches guide the fuzzer; only the harnesses link libFuzzer's main.
  # EIGEN_MALLOC_ALREADY_ALIGNED: as in scripts/run-sanitizers (Eigen and Ceres agree).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g1 -DEIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GMPXX REQUIRED IMPORTED_TARGET gmpxx gmp mpfr)
find_package(CGAL REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)

# Open MPI scales the tools out (docs/scaling.md). Optional: a build without it runs every
# tool as one process; on by default where CMake finds MPI.
find_package(MPI COMPONENTS CXX QUIET)
option(AOS_MPI "Build the tools with MPI (mpirun -np K; docs/scaling.md)" ${MPI_CXX_FOUND})
if(AOS_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "AOS_MPI=ON but CMake found no MPI: install libopenmpi-dev and openmpi-bin "
                      "(scripts/install-deps does) or configure with -DAOS_MPI=OFF")
endif()
message(STATUS "AOS_MPI: ${AOS_MPI}")

# Eigen's matrix products take their packing workspace from the stack up to this size and
# from the heap above it. The planner's batched LSTM products need about 2.1 MB (1024 x
# 1024 weights, 8 columns), so with the default 128 KB every network step would allocate.
# 4 MB keeps them on the stack (threads here have 8 MB stacks). One value for every
# target, so that Eigen's templates are the same in every translation unit.
add_compile_definitions(EIGEN_STACK_ALLOCATION_LIMIT=4194304)

# Warnings for our own targets only (never global flags).
add_library(aos_warnings INTERFACE)
target_compile_options(aos_warnings INTERFACE -Wall -Wextra -Wpedantic)

# Where Debian's netlib reference BLAS and LAPACK live (solvers/CMakeLists.txt: why).
set(AOS_REFERENCE_BLAS_DIR /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/blas)
set(AOS_REFERENCE_LAPACK_DIR /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/lapack)

add_subdirectory(src/common)
add_subdirectory(geometry)
add_subdirectory(src/sim)
add_subdirectory(solvers)
add_subdirectory(src/benchmark)
add_subdirectory(src/detect)
add_subdirectory(src/plan)
add_subdirectory(train)
add_subdirectory(src/cli)

if(AOS_BUILD_PYTHON)
  add_subdirectory(src/python)
endif()
include(cmake/AosLayering.cmake)
aos_check_layering()
if(AOS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AOS_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
