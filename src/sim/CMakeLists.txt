# aos_sim: rooms, objects, the agent's actions, the renderer and the Env API.
add_library(aos_simulator STATIC
  actuation_noise.cpp
  agent.cpp
  env.cpp
  image_io.cpp
  lighting.cpp
  mesh_builder.cpp
  renderer.cpp
  scene.cpp
  sensor_noise.cpp
  shapes.cpp
  target_view.cpp
  world.cpp
)
target_include_directories(aos_simulator PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_simulator PUBLIC aos_geometry PRIVATE aos_warnings ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
