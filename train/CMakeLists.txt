# aos_train: what only training needs: the detector and stop controller's fits (Ceres stays
# behind solvers/), the planner's search environment, A2C, imitation and optimisers (Eigen
# only). The planner at inference is aos_plan (src/plan/).
add_library(aos_train STATIC
  a2c.cpp
  baselines/cmp_a2c.cpp
  baselines/cmp_training.cpp
  baselines/dnn_rl_training.cpp
  baselines/dqn_training.cpp
  baselines/td_rl_targets.cpp
  checkpoint_clock.cpp
  detector_config.cpp
  detector_evaluation.cpp
  detector_range.cpp
  detector_training.cpp
  fit_common.cpp
  imitation.cpp
  journaled_items.cpp
  planner_config.cpp
  planner_training.cpp
  search_environment.cpp
  track_training.cpp
)
target_include_directories(aos_train PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_train PUBLIC aos_plan aos_detect aos_solvers aos_benchmark aos_distributed nlohmann_json::nlohmann_json PRIVATE aos_warnings yaml-cpp ${OpenCV_LIBS})
