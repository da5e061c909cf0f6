# aos_benchmark: samples, metrics, episode logs, the episode runner (Algorithm 1).
add_library(aos_benchmark STATIC
  benchmark_config.cpp
  episode_figure.cpp
  episode_log.cpp
  evaluation.cpp
  metrics.cpp
  oracle.cpp
  oracle_teacher.cpp
  runner.cpp
  sample.cpp
  viewpoints.cpp
)
target_include_directories(aos_benchmark PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_benchmark PUBLIC aos_simulator aos_solvers PRIVATE aos_warnings nlohmann_json::nlohmann_json yaml-cpp ${OpenCV_LIBS})
