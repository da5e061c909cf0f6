# libFuzzer harnesses, one per reader (docs/reliability.md). Built only in a clang tree
# configured with -DAOS_BUILD_FUZZERS=ON (scripts/run-fuzz does this): the whole project
# is then compiled with coverage instrumentation, ASan and UBSan, and `cmake --build
# --target fuzzers` builds the harnesses and only the libraries they need.
set(AOS_FUZZ_HARNESSES
  box_pairs_csv box_spec samples manifest episode_log budgets configs agent_text detector_model planner_model
  item_journal)
add_custom_target(fuzzers)
foreach(name IN LISTS AOS_FUZZ_HARNESSES)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(fuzz_${name} PRIVATE aos_train aos_detect aos_benchmark aos_warnings)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(fuzzers fuzz_${name})
endforeach()
