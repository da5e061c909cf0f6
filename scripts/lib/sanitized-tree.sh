# Sourced by scripts/run-sanitizers and scripts/run-fuzz: one build tree serves both.
# clang, -O1, AddressSanitizer + UndefinedBehaviorSanitizer and libFuzzer's coverage
# instrumentation on every translation unit (-DAOS_BUILD_FUZZERS=ON; CMakeLists.txt has
# the flags). One tree instead of a gcc tree for the tests and a clang tree for the
# harnesses halves CI's sanitizer build (docs/reliability.md, "CI time").
# -DAOS_MPI=OFF: Open MPI's own allocations at exit would flood LeakSanitizer; the MPI
# paths run in the Release suite (tests/mpi_cli_test.cpp), which skips here with its reason.

# configure_sanitized_tree DIR: configures DIR (a tree configured otherwise, e.g. by an
# older gcc-based run-sanitizers, is removed first: it is only a build folder).
configure_sanitized_tree() {
  local dir=$1
  if [[ -f "$dir/CMakeCache.txt" ]] && ! grep -q '^AOS_BUILD_FUZZERS:BOOL=ON' "$dir/CMakeCache.txt"; then
    echo "sanitized tree: $dir was configured without AOS_BUILD_FUZZERS; removing it and configuring afresh"
    rm -rf "$dir"
  fi
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" -DAOS_BUILD_FUZZERS=ON -DAOS_BUILD_PYTHON=OFF -DAOS_MPI=OFF \
    > "$dir.configure.log" 2>&1 || { cat "$dir.configure.log" >&2; return 1; }
}
