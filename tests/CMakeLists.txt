find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(geometry_tests
  box_iou_test.cpp
  box_section_test.cpp
  oriented_box_test.cpp
  room_test.cpp
  visibility_test.cpp
  box_pair_csv_test.cpp
)
target_link_libraries(geometry_tests PRIVATE aos_geometry GTest::gtest_main aos_warnings)
gtest_discover_tests(geometry_tests DISCOVERY_TIMEOUT 60)

add_executable(sim_tests
  sim_agent_test.cpp
  sim_renderer_test.cpp
  sim_scene_test.cpp
  sim_world2_test.cpp
)
target_link_libraries(sim_tests PRIVATE aos_simulator GTest::gtest_main ${OpenCV_LIBS} aos_warnings)
target_compile_definitions(sim_tests PRIVATE AOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(sim_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1200)

add_executable(benchmark_tests benchmark_metrics_test.cpp benchmark_oracle_test.cpp benchmark_samples_test.cpp
                               episode_figure_test.cpp)
target_link_libraries(benchmark_tests PRIVATE aos_benchmark GTest::gtest_main ${OpenCV_LIBS} aos_warnings)
target_compile_definitions(benchmark_tests PRIVATE AOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AOS_REFERENCE_BLAS_DIR="${AOS_REFERENCE_BLAS_DIR}" AOS_REFERENCE_LAPACK_DIR="${AOS_REFERENCE_LAPACK_DIR}")
gtest_discover_tests(benchmark_tests DISCOVERY_TIMEOUT 60)

add_executable(solver_tests solvers_viewpoint_test.cpp)
target_link_libraries(solver_tests PRIVATE aos_benchmark GTest::gtest_main aos_warnings)
gtest_discover_tests(solver_tests DISCOVERY_TIMEOUT 60)

add_executable(sim_alloc_tests sim_alloc_test.cpp)
target_link_libraries(sim_alloc_tests PRIVATE aos_simulator GTest::gtest_main aos_warnings)
gtest_discover_tests(sim_alloc_tests DISCOVERY_TIMEOUT 60)

add_executable(cli_tests aos_iou_cli_test.cpp aos_sim_cli_test.cpp aos_fit_detector_cli_test.cpp)
target_link_libraries(cli_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json ${OpenCV_LIBS} aos_warnings)
target_include_directories(cli_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(cli_tests PRIVATE AOS_IOU_BINARY="$<TARGET_FILE:aos_iou>"
                                             AOS_SIM_BINARY="$<TARGET_FILE:aos_sim>"
                                             AOS_MAKE_BENCHMARK_BINARY="$<TARGET_FILE:aos_make_benchmark>"
                                             AOS_EVAL_BINARY="$<TARGET_FILE:aos_eval>"
                                             AOS_FIT_DETECTOR_BINARY="$<TARGET_FILE:aos_fit_detector>")
add_dependencies(cli_tests aos_iou aos_sim aos_make_benchmark aos_eval aos_fit_detector)
gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60)

# Kills real child processes and points them at unwritable outputs (docs/reliability.md).
add_executable(fault_tests faults_cli_test.cpp)
target_link_libraries(fault_tests PRIVATE GTest::gtest_main aos_warnings)
target_include_directories(fault_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(fault_tests PRIVATE AOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               AOS_IOU_BINARY="$<TARGET_FILE:aos_iou>"
                                               AOS_SIM_BINARY="$<TARGET_FILE:aos_sim>"
                                               AOS_MAKE_BENCHMARK_BINARY="$<TARGET_FILE:aos_make_benchmark>"
                                               AOS_EVAL_BINARY="$<TARGET_FILE:aos_eval>")
add_dependencies(fault_tests aos_iou aos_sim aos_make_benchmark aos_eval)
gtest_discover_tests(fault_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

add_executable(planner_tests planner_network_test.cpp conv_encoder_test.cpp planner_training_test.cpp frontier_policy_test.cpp dnn_rl_test.cpp dqn_test.cpp
  td_rl_test.cpp value_iteration_test.cpp egocentric_map_test.cpp cmp_test.cpp staged_work_test.cpp item_journal_test.cpp atomic_file_test.cpp
  output_lock_test.cpp)
target_link_libraries(planner_tests PRIVATE aos_train GTest::gtest_main aos_warnings)
target_compile_definitions(planner_tests PRIVATE AOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(planner_tests DISCOVERY_TIMEOUT 60)

# Compiles the network itself with Eigen's run-time allocation check (a binary of its own:
# it replaces operator new and Eigen's assertion macro).
add_executable(planner_alloc_tests planner_alloc_test.cpp ${PROJECT_SOURCE_DIR}/src/plan/planner_network.cpp
  ${PROJECT_SOURCE_DIR}/src/plan/conv_encoder.cpp)
target_link_libraries(planner_alloc_tests PRIVATE aos_common Eigen3::Eigen GTest::gtest_main aos_warnings)
target_include_directories(planner_alloc_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(planner_alloc_tests PRIVATE -include ${PROJECT_SOURCE_DIR}/tests/eigen_no_malloc.h)
gtest_discover_tests(planner_alloc_tests DISCOVERY_TIMEOUT 60)

add_executable(planner_cli_tests aos_train_planner_cli_test.cpp)
target_link_libraries(planner_cli_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json aos_warnings)
target_include_directories(planner_cli_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(planner_cli_tests PRIVATE AOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                     AOS_TRAIN_PLANNER_BINARY="$<TARGET_FILE:aos_train_planner>"
                                                     AOS_MAKE_BENCHMARK_BINARY="$<TARGET_FILE:aos_make_benchmark>"
                                                     AOS_EVAL_BINARY="$<TARGET_FILE:aos_eval>")
add_dependencies(planner_cli_tests aos_train_planner aos_make_benchmark aos_eval)
gtest_discover_tests(planner_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

# scripts/reproduce --quick twice on the 30-per-split benchmark: the same tables (docs/results.md's maker).
add_test(NAME Reproduce.QuickTablesTwiceTheSame
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reproduce_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/bin)
set_tests_properties(Reproduce.QuickTablesTwiceTheSame PROPERTIES TIMEOUT 900)

# Benchmarks (not run by ctest; run by hand: build/tests/bench/...).
find_package(benchmark REQUIRED)
add_executable(iou_bench bench/iou_bench.cpp)
target_link_libraries(iou_bench PRIVATE aos_geometry benchmark::benchmark aos_warnings)
set_target_properties(iou_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
add_executable(geometry_bench bench/geometry_bench.cpp)
target_link_libraries(geometry_bench PRIVATE aos_geometry benchmark::benchmark aos_warnings)
set_target_properties(geometry_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
# Adversarial IoU: ctest runs 200,000 pairs; the 10-million pass is run by hand
# (build/bench/iou_adversarial, docs/reliability.md).
add_executable(iou_adversarial bench/iou_adversarial.cpp)
target_link_libraries(iou_adversarial PRIVATE aos_geometry aos_warnings)
set_target_properties(iou_adversarial PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
add_test(NAME IouAdversarial.ShortPass COMMAND iou_adversarial --pairs 200000 --exact-every 200)
add_executable(sim_bench bench/sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE aos_simulator benchmark::benchmark aos_warnings)
set_target_properties(sim_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

add_executable(detector_fits_tests detector_fits_test.cpp)
target_link_libraries(detector_fits_tests PRIVATE aos_solvers GTest::gtest_main aos_warnings)
gtest_discover_tests(detector_fits_tests DISCOVERY_TIMEOUT 60)

add_executable(detect_tests detect_test.cpp)
target_link_libraries(detect_tests PRIVATE aos_detect GTest::gtest_main aos_warnings)
target_compile_definitions(detect_tests PRIVATE AOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(detect_tests DISCOVERY_TIMEOUT 60)
add_executable(detect_bench bench/detect_bench.cpp)
target_link_libraries(detect_bench PRIVATE aos_detect benchmark::benchmark aos_warnings)
set_target_properties(detect_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
add_executable(conv_bench bench/conv_bench.cpp)
target_link_libraries(conv_bench PRIVATE aos_plan benchmark::benchmark aos_warnings)
set_target_properties(conv_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

add_executable(planner_bench bench/planner_bench.cpp)
target_link_libraries(planner_bench PRIVATE aos_train benchmark::benchmark aos_warnings)
target_compile_definitions(planner_bench PRIVATE AOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(planner_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
add_executable(fit_bench bench/fit_bench.cpp)
target_link_libraries(fit_bench PRIVATE aos_solvers benchmark::benchmark aos_warnings)
set_target_properties(fit_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

add_executable(detector_training_tests detector_training_test.cpp detector_range_test.cpp)
target_link_libraries(detector_training_tests PRIVATE aos_train GTest::gtest_main nlohmann_json::nlohmann_json aos_warnings)
target_compile_definitions(detector_training_tests PRIVATE AOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(detector_training_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

add_executable(target_track_tests target_track_test.cpp)
target_link_libraries(target_track_tests PRIVATE aos_detect GTest::gtest_main aos_warnings)
target_compile_definitions(target_track_tests PRIVATE AOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(target_track_tests DISCOVERY_TIMEOUT 60)

add_executable(detect_alloc_tests detect_alloc_test.cpp)
target_link_libraries(detect_alloc_tests PRIVATE aos_detect GTest::gtest_main aos_warnings)
gtest_discover_tests(detect_alloc_tests DISCOVERY_TIMEOUT 60)

# The results scripts' own units (scripts/paired.py: the paired differences of docs/results.md).
if(Python3_EXECUTABLE)
  add_test(NAME Scripts.paired_differences
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_paired.py)
  set_tests_properties(Scripts.paired_differences PROPERTIES TIMEOUT 120 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  # scripts/claims.py: the claims table's verdicts, computed from the paired intervals.
  add_test(NAME Scripts.claims_verdicts
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_claims.py)
  set_tests_properties(Scripts.claims_verdicts PROPERTIES TIMEOUT 120 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  # scripts/tuning.py: the val numbers behind the competitors' tuning choices (docs/baselines.md).
  add_test(NAME Scripts.tuning_choices
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_tuning.py)
  set_tests_properties(Scripts.tuning_choices PROPERTIES TIMEOUT 120 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  # scripts/frontier_settings.py: the frontier's settings file and its choice on val.
  add_test(NAME Scripts.frontier_settings
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_frontier_settings.py)
  set_tests_properties(Scripts.frontier_settings PROPERTIES TIMEOUT 120 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  # scripts/check_docs.py: every link and image of the docs names a file that exists, and no
  # heading is titled by a session.
  add_test(NAME Scripts.docs_links
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_check_docs.py)
  set_tests_properties(Scripts.docs_links PROPERTIES TIMEOUT 120 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  # The crash campaign, short (docs/reliability.md), one test a long tool so that ctest runs
  # them side by side: 2 SIGKILLs at uniform moments with resumes, 1 SIGTERM, a full tmpfs
  # during a checkpoint (as root) and the refused checkpoints; every resume must give the
  # reference bytes (about 20 s a tool on an idle 2-core machine).
  foreach(tool detector benchmark a2c imitation dqn dnn-rl cmp-dagger cmp-a2c)
    add_test(NAME CrashCampaign.${tool}
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/run-crash-campaign --kills 2 --sigterms 1
                     --tools ${tool} --bin ${PROJECT_BINARY_DIR}/bin)
    set_tests_properties(CrashCampaign.${tool} PROPERTIES TIMEOUT 900 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()

# The Python package's pytest suites (docs/python.md), one ctest entry per file.
if(AOS_BUILD_PYTHON)
  foreach(suite test_env test_gym_contract test_iou_metrics test_vector_env)
    add_test(NAME Python.${suite}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/${suite}.py)
    set_tests_properties(Python.${suite} PROPERTIES TIMEOUT 600 ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;AOS_BIN_DIR=${PROJECT_BINARY_DIR}/bin;AOS_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
  endforeach()
  # pip install --no-build-isolation . into a fresh venv, then the example from outside the tree.
  add_test(NAME Python.PipInstallsIntoAFreshVenv
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python_pip_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(Python.PipInstallsIntoAFreshVenv PROPERTIES TIMEOUT 900)
  # cmake --install into a scratch prefix, then import from there (no PYTHONPATH to the build).
  add_test(NAME Python.InstallsAndImports
           COMMAND sh -c "prefix=$(mktemp -d) && ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix $prefix >/dev/null && cd / && PYTHONPATH=$prefix/${AOS_PYTHON_INSTALL_DIR} ${Python3_EXECUTABLE} -c 'import aos, sys; assert aos.__file__.startswith(sys.argv[1]), aos.__file__; assert aos.iou([0,0,0,1,1,1,0], [0.5,0,0,1,1,1,0]) == 1/3' $prefix; status=$?; rm -rf $prefix; exit $status")
endif()

# The processes of one job (docs/scaling.md): the single-process side always; the tools
# under mpirun where the build has MPI (the tests say why they skip otherwise).
add_executable(distributed_tests distributed_test.cpp)
target_link_libraries(distributed_tests PRIVATE aos_distributed GTest::gtest_main aos_warnings)
gtest_discover_tests(distributed_tests DISCOVERY_TIMEOUT 60)

add_executable(mpi_probe mpi_probe.cpp)
target_link_libraries(mpi_probe PRIVATE aos_distributed aos_warnings)
add_executable(mpi_cli_tests mpi_cli_test.cpp)
target_link_libraries(mpi_cli_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json aos_warnings)
target_include_directories(mpi_cli_tests PRIVATE ${PROJECT_SOURCE_DIR})
if(AOS_MPI)
  set(aos_mpi_built 1)
else()
  set(aos_mpi_built 0)
endif()
target_compile_definitions(mpi_cli_tests PRIVATE AOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" AOS_MPI_BUILT=${aos_mpi_built}
                                                 AOS_MPI_PROBE_BINARY="$<TARGET_FILE:mpi_probe>"
                                                 AOS_TRAIN_PLANNER_BINARY="$<TARGET_FILE:aos_train_planner>"
                                                 AOS_TRAIN_BASELINE_BINARY="$<TARGET_FILE:aos_train_baseline>"
                                                 AOS_MAKE_BENCHMARK_BINARY="$<TARGET_FILE:aos_make_benchmark>"
                                                 AOS_FIT_DETECTOR_BINARY="$<TARGET_FILE:aos_fit_detector>"
                                                 AOS_EVAL_BINARY="$<TARGET_FILE:aos_eval>")
add_dependencies(mpi_cli_tests mpi_probe aos_train_planner aos_train_baseline aos_make_benchmark aos_fit_detector aos_eval)
# RUN_SERIAL: ranks are processes; beside other tests on 2 cores they would crawl.
gtest_discover_tests(mpi_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
