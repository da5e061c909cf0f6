# aos_solvers: Ipopt and Ceres problems. Depends on geometry only; Ipopt and Ceres stay
# PRIVATE (no public header includes them).
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(Ceres REQUIRED)
add_library(aos_solvers STATIC
  detector_fits.cpp
  viewpoint_optimizer.cpp
)
target_include_directories(aos_solvers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_solvers PUBLIC aos_geometry PRIVATE aos_warnings PkgConfig::IPOPT Ceres::ceres)

# Reproducibility: Ceres pulls in ATLAS, whose LAPACK (dpotrf, which Ipopt calls) rounds
# differently depending on where the heap put its arrays, so the same viewpoint problem
# could end in different last bits from run to run. Every executable linking this library
# loads the netlib reference BLAS and LAPACK instead (packages libblas3, liblapack3): they
# are named first among its needed libraries, so their symbols win, and a DT_RPATH points
# the sonames libblas.so.3 / liblapack.so.3 at their directories. docs/design.md,
# "Determinism"; tests/benchmark_samples_test.cpp checks both the binding and the bits.
if(NOT EXISTS ${AOS_REFERENCE_BLAS_DIR}/libblas.so.3 OR
   NOT EXISTS ${AOS_REFERENCE_LAPACK_DIR}/liblapack.so.3)
  message(FATAL_ERROR "The reference BLAS/LAPACK (${AOS_REFERENCE_BLAS_DIR}/libblas.so.3, "
                      "${AOS_REFERENCE_LAPACK_DIR}/liblapack.so.3) are missing: run "
                      "scripts/install-deps (packages libblas3 liblapack3)")
endif()
target_link_options(aos_solvers INTERFACE
  "LINKER:--push-state,--no-as-needed" "-l:libblas.so.3" "-l:liblapack.so.3" "LINKER:--pop-state"
  "LINKER:--disable-new-dtags"
  "LINKER:-rpath,${AOS_REFERENCE_BLAS_DIR}:${AOS_REFERENCE_LAPACK_DIR}")
