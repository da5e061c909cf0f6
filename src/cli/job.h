#pragma once
// What every tool's main shares under mpirun (docs/scaling.md): an error ends the whole
// job, not just the process that met it, so no rank waits forever in a collective.

#include <exception>
#include <iostream>

#include "src/common/distributed.h"

namespace aos::cli {

/// Prints "[rank R/K: ]TOOL: what" to stderr, ends every rank of the job (MPI_Abort with
/// `code`) when there are several, and returns `code` for main to return.
inline int fail_job(const char* tool, const std::exception& e, int code) {
  std::cerr << aos::dist::rank_prefix() << tool << ": " << e.what() << std::endl;
  aos::dist::abort_job(code);
  return code;
}

}  // namespace aos::cli
