find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(geometry_tests
  box_iou_test.cpp
)
target_link_libraries(geometry_tests PRIVATE aos_geometry GTest::gtest_main aos_warnings)
gtest_discover_tests(geometry_tests DISCOVERY_TIMEOUT 60)
