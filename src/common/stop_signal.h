#pragma once
// A scheduler's preemption (docs/reliability.md, "SIGTERM"): the long tools catch SIGTERM,
// finish the step they are in, write a checkpoint and exit 0, so that `--resume` continues
// where they stopped. The handler only sets a flag; the trainers poll it between steps.

#include <stdexcept>
#include <string>

namespace aos {

/// Catches SIGTERM (and SIGINT) from now on: the first one sets the flag read by
/// stop_requested(), a second one ends the process at once (the default action). Call it
/// once in main, in a process of one rank (under mpirun the launcher's SIGTERM means that
/// another rank died, src/common/distributed.cpp).
void install_stop_handler();

/// Gives SIGTERM and SIGINT their default action back (a mode of a tool that keeps no
/// checkpoint); one that already arrived is raised again, so the process ends as it would
/// have.
void restore_default_stop_handler();

/// Whether SIGTERM or SIGINT arrived since install_stop_handler().
bool stop_requested();

/// Tests: as if the signal had arrived (or not).
void set_stop_requested(bool requested);

/// Thrown by a trainer after it wrote its checkpoint because a stop was requested; the tool
/// prints what() and exits 0.
class StopRequested : public std::runtime_error {
 public:
  explicit StopRequested(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace aos
