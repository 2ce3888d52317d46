// Sample sets in the H5MD 1.1 layout (docs/output-format.md).
#pragma once

#include <hdf5.h>

#include <string>
#include <vector>

#include "core/simulation.hpp"

namespace silo {

class SampleWriter {
 public:
  SampleWriter(const Simulation& sim, long snapshot_every);
  // Record the current state as the next frame.
  void record(const Simulation& sim);
  // Whether the next frame is a full snapshot, whose contacts need the pair forces kept
  // (Simulation::keep_pair_forces).
  bool snapshot_next() const { return snapshot_every_ > 0 && ((long)rows_.size() + 1) % snapshot_every_ == 0; }
  // Write the frames into an open output file (h5::AtomicFile; the caller commits it).
  void write(hid_t file, const Simulation& sim) const;

 private:
  struct Row {
    int64_t id;
    double x, y, z, vx, vy, vz, d;
  };
  long snapshot_every_;
  double margin_, half_height_;
  long start_step_;
  double start_time_, start_mass_;
  int64_t start_count_;
  std::vector<int64_t> step_, count_, outflow_count_, contacts_;
  std::vector<double> time_, outflow_mass_, kinetic_, overlap_;
  std::vector<std::vector<Row>> rows_;
  std::vector<int64_t> snap_step_;
  std::vector<double> snap_time_, snap_pos_, snap_vel_, snap_omega_, snap_force_;
  std::vector<int64_t> snap_count_;                 // [S, N] contacts per grain
  std::vector<std::vector<int64_t>> snap_pairs_;    // per snapshot: the contact network's id pairs
  std::vector<std::vector<double>> snap_normal_;    // per snapshot: each pair's normal force
};

}  // namespace silo
