# aos_geometry: boxes, IoU, room geometry, visibility. Depends on Eigen, GMP and CGAL only
# (CGAL and GMP stay PRIVATE: no public header includes them).
add_library(aos_geometry STATIC
  oriented_box.cpp
  box_iou_fast.cpp
  internal/box_section_volume.cpp
  box_iou_exact.cpp
  box_iou_exact_reference.cpp
  internal/exact_rounding.cpp
  box_pair_csv.cpp
  scene_mesh.cpp
  camera.cpp
  room.cpp
  visibility.cpp
)
target_include_directories(aos_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_geometry
  PUBLIC aos_common Eigen3::Eigen
  PRIVATE aos_warnings PkgConfig::GMPXX CGAL::CGAL)
