#include "stages/progress.hpp"

#include <cmath>
#include <cstdio>

#include "core/simulation.hpp"

namespace silo {

std::string format_duration(double s) {
  char buf[64];
  if (!std::isfinite(s) || s < 0) return "?";
  long t = (long)std::lround(s);
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm%02lds", t / 3600, (t / 60) % 60, t % 60);
  else if (t >= 60)
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%lds", t);
  return buf;
}

Progress::Progress(std::string stage, long total, double interval, bool bound)
    : stage_(std::move(stage)), total_(total), interval_(interval), bound_(bound) {
  start_ = last_ = clock::now();
}

double Progress::elapsed() const { return std::chrono::duration<double>(clock::now() - start_).count(); }

void Progress::update(long done, const Simulation& sim, bool force) {
  const auto now = clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (first_) {
    last_mass_ = sim.outflow_mass();
    last_time_ = sim.time();
    first_ = false;
  }
  if (!force && since < interval_) return;
  const double total_s = std::chrono::duration<double>(now - start_).count();
  const double rate = since > 0 ? (double)(done - last_done_) * sim.grain_count() / since : 0;
  const double per_step = done > 0 ? total_s / done : 0;
  const double eta = per_step * (total_ - done);
  const double dt_sim = sim.time() - last_time_;
  const double q = dt_sim > 0 ? (sim.outflow_mass() - last_mass_) / dt_sim : 0;
  std::fprintf(stderr,
               "[%s] step %ld/%ld%s (%.1f%%) t=%.3f | %.3g particle-steps/s | elapsed %s, ETA %s%s | KE=%.4g | "
               "contacts=%ld | max overlap=%.2e | Q=%.3g\n",
               stage_.c_str(), done, total_, bound_ ? " (at most)" : "", total_ > 0 ? 100.0 * done / total_ : 100.0,
               sim.time(), rate, format_duration(total_s).c_str(), format_duration(eta).c_str(),
               bound_ ? " (at most)" : "", sim.kinetic_energy(), sim.contact_count(), sim.max_overlap(), q);
  std::fflush(stderr);
  last_ = now;
  last_done_ = done;
  last_mass_ = sim.outflow_mass();
  last_time_ = sim.time();
}

}  // namespace silo
