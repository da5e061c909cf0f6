# aos_train: fitting the learned agent's parts: the detector and stop controller (Ceres
# stays behind solvers/), and the planner's networks, A2C and imitation (Eigen only).
add_library(aos_train STATIC
  a2c.cpp
  detector_config.cpp
  detector_evaluation.cpp
  detector_training.cpp
  imitation.cpp
  planner_config.cpp
  planner_encoder.cpp
  planner_model.cpp
  planner_network.cpp
  planner_policy.cpp
  planner_training.cpp
  search_environment.cpp
)
target_include_directories(aos_train PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_train PUBLIC aos_detect aos_solvers aos_benchmark nlohmann_json::nlohmann_json PRIVATE aos_warnings yaml-cpp ${OpenCV_LIBS})
