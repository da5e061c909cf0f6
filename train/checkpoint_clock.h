#pragma once
// When the long trainings write their checkpoints (docs/reliability.md, "Checkpoints"):
// at least every `every_seconds` of wall time (the tools' --checkpoint-minutes, default 5),
// and at once when SIGTERM asks the run to stop. A checkpoint holds the whole state of the
// run, so when it is written never changes the run's bytes, only how much a kill loses.

#include <chrono>
#include <cstdint>
#include <string>

namespace aos::train {

/// The tools' default interval between checkpoints.
inline constexpr double kDefaultCheckpointSeconds = 300.0;

class CheckpointClock {
 public:
  /// every_seconds = 0: a checkpoint at every opportunity (tests, the crash campaign).
  explicit CheckpointClock(double every_seconds);

  /// Whether to write a checkpoint now: the interval has passed since the last one (or the
  /// start), or a stop was requested. Under mpirun rank 0's answer is every rank's (a
  /// collective: call it at the same point on every rank).
  bool due();
  /// Whether the run should end after the checkpoint due() asked for (SIGTERM arrived).
  bool stopping() const { return stopping_; }

  /// Records a checkpoint that took `seconds` to write and restarts the interval.
  void wrote(double seconds);
  int written() const { return written_; }
  double write_seconds() const { return write_seconds_; }
  /// "N checkpoints in X s (Y % of the run's Z s)".
  std::string summary() const;

 private:
  using Clock = std::chrono::steady_clock;
  double every_seconds_;
  Clock::time_point start_, last_;
  bool stopping_ = false;
  int written_ = 0;
  double write_seconds_ = 0.0;
};

/// The message of the StopRequested a trainer throws after its SIGTERM checkpoint.
std::string stopped_message(const std::string& checkpoint, const std::string& where);

}  // namespace aos::train
