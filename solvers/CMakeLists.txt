# aos_solvers: Ipopt and Ceres problems. Depends on geometry only; Ipopt and Ceres stay
# PRIVATE (no public header includes them).
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(Ceres REQUIRED)
add_library(aos_solvers STATIC
  viewpoint_optimizer.cpp
)
target_include_directories(aos_solvers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_solvers PUBLIC aos_geometry PRIVATE aos_warnings PkgConfig::IPOPT Ceres::ceres)
