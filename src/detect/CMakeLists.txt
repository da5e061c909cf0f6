# aos_detect: proposals, region features, the detector and stop controller at inference.
# No Ceres here: the heads are fitted in solvers/ and train/.
add_library(aos_detect STATIC
  box_head.cpp
  detector.cpp
  detector_model.cpp
  frame_points.cpp
  pixel_loops.cpp
  proposals.cpp
  region_features.cpp
  target_track.cpp
  track_model.cpp
  tracked_stop.cpp
)
target_include_directories(aos_detect PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_detect PUBLIC aos_benchmark PRIVATE aos_warnings ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
# The per-pixel loops vectorise only when a float compare or division may be speculated:
# no FP traps are ever enabled, and sqrt need not set errno. Neither flag changes a result.
target_compile_options(aos_detect PRIVATE -fno-math-errno -fno-trapping-math)
