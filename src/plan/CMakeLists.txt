# aos_plan: the planner at inference: observation features, the networks (each layer keeps
# its backward pass beside the forward), model files, the policy the runner calls and the
# named methods of the paper's tables.
# Acting (aos_eval, the Python module) links this, never aos_train.
add_library(aos_plan STATIC
  cmp_network.cpp
  cmp_policy.cpp
  dnn_rl_policy.cpp
  dqn_policy.cpp
  egocentric_map.cpp
  frontier_policy.cpp
  frontier_settings.cpp
  methods.cpp
  model_files.cpp
  conv_encoder.cpp
  image_observation.cpp
  occlusion_map.cpp
  planner_encoder.cpp
  planner_model.cpp
  planner_network.cpp
  planner_policy.cpp
  target_images.cpp
  value_iteration.cpp
)
target_include_directories(aos_plan PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_plan PUBLIC aos_detect aos_benchmark nlohmann_json::nlohmann_json PRIVATE aos_warnings ${OpenCV_LIBS})
