#pragma once
// Forced into every file of the planner allocation test (-include): Eigen checks at run
// time that no heap allocation happens while it is disallowed, and its assertions throw
// instead of aborting so that the test can report them.
#include <stdexcept>
#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x)                                                             \
  do {                                                                              \
    if (!(x)) throw std::runtime_error("Eigen assertion failed: " #x);              \
  } while (false)
