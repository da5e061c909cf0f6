# aos_train: fitting the learned agent's parts (the detector and stop controller now; the
# planner's networks, A2C and imitation next). Ceres stays behind solvers/.
add_library(aos_train STATIC
  detector_config.cpp
  detector_evaluation.cpp
  detector_training.cpp
)
target_include_directories(aos_train PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_train PUBLIC aos_detect aos_solvers aos_benchmark PRIVATE aos_warnings nlohmann_json::nlohmann_json yaml-cpp ${OpenCV_LIBS})
