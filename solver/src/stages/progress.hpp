// A progress line every few seconds for long stages: stage, step and total, simulated time,
// particle-steps per second, ETA, kinetic energy, current flow rate.
#pragma once

#include <chrono>
#include <string>

namespace silo {

class Simulation;

class Progress {
 public:
  Progress(std::string stage, long total_steps, double interval_seconds, bool total_is_bound = false);
  // Print if the interval has passed (or if force). `done` counts steps since the stage began.
  void update(long done, const Simulation& sim, bool force = false);
  double elapsed() const;

 private:
  using clock = std::chrono::steady_clock;
  std::string stage_;
  long total_;
  double interval_;
  bool bound_;
  clock::time_point start_, last_;
  long last_done_ = 0;
  double last_mass_ = 0, last_time_ = 0;
  bool first_ = true;
};

std::string format_duration(double seconds);

}  // namespace silo
