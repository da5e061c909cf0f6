#include "train/checkpoint_clock.h"

#include <cstdio>

#include "src/common/distributed.h"
#include "src/common/error.h"
#include "src/common/stop_signal.h"

namespace aos::train {

CheckpointClock::CheckpointClock(double every_seconds) : every_seconds_(every_seconds), start_(Clock::now()), last_(start_) {
  if (!(every_seconds >= 0.0)) {
    throw InputError("--checkpoint-minutes: must be >= 0, got " + format_short(every_seconds / 60.0));
  }
}

bool CheckpointClock::due() {
  char decision = 0;
  if (dist::is_root()) {
    const double since = std::chrono::duration<double>(Clock::now() - last_).count();
    if (stop_requested()) decision = 2;
    else if (since >= every_seconds_) decision = 1;
  }
  if (dist::ranks() > 1) decision = dist::broadcast(std::string(1, decision)).at(0);
  if (decision == 2) stopping_ = true;
  return decision != 0;
}

void CheckpointClock::wrote(double seconds) {
  ++written_;
  write_seconds_ += seconds;
  last_ = Clock::now();
}

std::string CheckpointClock::summary() const {
  const double run = std::chrono::duration<double>(Clock::now() - start_).count();
  char line[160];
  std::snprintf(line, sizeof line, "%d checkpoints in %.2f s (%.2f %% of the run's %.0f s)", written_, write_seconds_,
                run > 0 ? 100.0 * write_seconds_ / run : 0.0, run);
  return line;
}

std::string stopped_message(const std::string& checkpoint, const std::string& where) {
  return "stopped by a signal " + where + "; the checkpoint " + checkpoint + " holds the run: continue with --resume";
}

}  // namespace aos::train
