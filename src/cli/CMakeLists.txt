# One thin main per tool. CLI11 is slow to compile (~11 s a TU): only here.
add_executable(aos_iou aos_iou.cpp)
target_link_libraries(aos_iou PRIVATE aos_geometry aos_benchmark CLI11::CLI11 aos_warnings)
set_target_properties(aos_iou PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(aos_sim aos_sim.cpp)
target_link_libraries(aos_sim PRIVATE aos_simulator aos_benchmark CLI11::CLI11 aos_warnings)
set_target_properties(aos_sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(aos_make_benchmark aos_make_benchmark.cpp)
target_link_libraries(aos_make_benchmark PRIVATE aos_benchmark aos_distributed CLI11::CLI11 aos_warnings)
set_target_properties(aos_make_benchmark PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(aos_eval aos_eval.cpp)
target_link_libraries(aos_eval PRIVATE aos_benchmark aos_detect aos_plan aos_distributed CLI11::CLI11 aos_warnings)
set_target_properties(aos_eval PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
add_executable(aos_fit_detector aos_fit_detector.cpp)
target_link_libraries(aos_fit_detector PRIVATE aos_train CLI11::CLI11 aos_warnings)
set_target_properties(aos_fit_detector PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(aos_train_baseline aos_train_baseline.cpp)
target_link_libraries(aos_train_baseline PRIVATE aos_train CLI11::CLI11 aos_warnings)
set_target_properties(aos_train_baseline PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(aos_train_planner aos_train_planner.cpp)
target_link_libraries(aos_train_planner PRIVATE aos_train CLI11::CLI11 aos_warnings)
set_target_properties(aos_train_planner PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
