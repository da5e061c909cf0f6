#pragma once
// What every tool's main shares under mpirun (docs/scaling.md): an error ends the whole
// job, not just the process that met it, so no rank waits forever in a collective.

#include <exception>
#include <iostream>

#include "src/common/distributed.h"
#include "src/common/stop_signal.h"

namespace aos::cli {

/// Prints "[rank R/K: ]TOOL: what" to stderr, ends every rank of the job (MPI_Abort with
/// `code`) when there are several, and returns `code` for main to return.
inline int fail_job(const char* tool, const std::exception& e, int code) {
  std::cerr << aos::dist::rank_prefix() << tool << ": " << e.what() << std::endl;
  aos::dist::abort_job(code);
  return code;
}

/// A long tool catches SIGTERM from the first line of main (MPI's start alone takes a few
/// tenths of a second): it writes a checkpoint and exits 0 (docs/reliability.md, "SIGTERM").
inline void catch_preemption() { aos::install_stop_handler(); }

/// After dist::Session: under mpirun the launcher's SIGTERM keeps its meaning, that another
/// rank died (rank 0's handler in src/common/distributed.cpp); the other ranks get the
/// default action back.
inline void preemption_under_mpi() {
  if (aos::dist::ranks() > 1 && !aos::dist::is_root()) aos::restore_default_stop_handler();
}

/// What a tool prints when a SIGTERM stopped it after its checkpoint; main returns 0.
inline int stopped_job(const aos::StopRequested& e) {
  std::cout << e.what() << std::endl;
  return 0;
}

}  // namespace aos::cli
