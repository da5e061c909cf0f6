find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(geometry_tests
  box_iou_test.cpp
  oriented_box_test.cpp
  room_test.cpp
  visibility_test.cpp
)
target_link_libraries(geometry_tests PRIVATE aos_geometry GTest::gtest_main aos_warnings)
gtest_discover_tests(geometry_tests DISCOVERY_TIMEOUT 60)

# Benchmarks (not run by ctest; run by hand: build/tests/bench/...).
find_package(benchmark REQUIRED)
add_executable(iou_bench bench/iou_bench.cpp)
target_link_libraries(iou_bench PRIVATE aos_geometry benchmark::benchmark aos_warnings)
set_target_properties(iou_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
