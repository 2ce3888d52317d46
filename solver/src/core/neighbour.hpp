// Neighbour search: a 2-D cell grid over the silo's front view (x, y; the silo is about one grain
// thick, so a cell spans the whole thickness), periodic in y, and Verlet lists with a skin.
// It knows nothing about forces: it returns who may touch whom.
#pragma once

#include <cstdint>
#include <vector>

#include "particles/grains.hpp"

namespace silo {

struct CellGrid {
  double x0 = 0, y0 = 0;      // lower corner
  double cx = 1, cy = 1;      // cell sizes (>= the cutoff)
  int nx = 1, ny = 1;         // ny >= 3: periodic images of a cell are never scanned twice
  double Ly = 1;              // periodic length in y

  CellGrid() = default;
  CellGrid(double x_min, double x_max, double y_min, double y_max, double cutoff);
  int cell_x(double x) const;
  int cell_y(double y) const;
  int cell(double x, double y) const { return cell_y(y) * nx + cell_x(x); }
  int count() const { return nx * ny; }
  // Periodic minimum image of a y separation.
  double wrap_dy(double dy) const {
    if (dy > 0.5 * Ly) return dy - Ly;
    if (dy < -0.5 * Ly) return dy + Ly;
    return dy;
  }
};

// Below this many grains a step is too short for threads to pay: loops run serially (the results
// are the same either way). CoreSettings::parallel_threshold, so that tests can force threads.
long parallel_threshold();
void set_parallel_threshold(long grains);

class NeighbourList {
 public:
  // Grains sorted by (cell, id): order[k] is the old index of the grain that goes to position k.
  void sort_order(const CellGrid& grid, const Grains& g, const std::vector<uint32_t>& index_of_id,
                  std::vector<uint32_t>& order);

  // Lists for grains already sorted by cell: every pair closer than R_i + R_j + skin, each once.
  void build(const CellGrid& grid, const Grains& g, double skin);
  // Candidate bumps of each grain.
  void build_fixed(const CellGrid& grid, const Grains& g, const FixedGrains& f, double skin);
  void bin_fixed(const CellGrid& grid, FixedGrains& f) const;

  // Per grain k, entries [start[k], start[k+1]): partners sorted by id, with the pair they belong to.
  // Entries [start[k], higher[k]) have partners of lower id (k is the pair's second grain), the rest
  // higher id (k is the pair's first grain): the visit subtracts the first run's forces, adds the rest.
  std::vector<uint32_t> start, higher, partner, entry_pair;
  // Pairs: memory indices, id(pair_i) < id(pair_j), in order of pair_i.
  std::vector<uint32_t> pair_i, pair_j;
  // The pair pass's tiles: grains [t tile_grains, (t+1) tile_grains) in memory order. A pair is its first
  // grain's tile's; tile t's pairs are [tile_pair[t], tile_pair[t+1]). The pair pass sums a tile's pairs
  // into its own grains; a pair whose second grain lies in another tile is a cross pair, and that grain
  // gathers it: the grains with cross pairs are cross_grain, and cross_grain[c]'s cross pairs are
  // [cross_start[c], cross_start[c+1]) of cross_pair, in partner id order. The tiles are fixed (not the
  // threads' shares), so the sums are the same bits whatever the thread count.
  static constexpr long tile_grains = 512;
  std::vector<uint32_t> tile_pair, cross_grain, cross_start, cross_pair;
  // Per grain k, candidate bumps [fixed_start[k], fixed_start[k+1]), by bump index.
  std::vector<uint32_t> fixed_start, fixed_bump;

 private:
  std::vector<uint32_t> cell_start_, in_cell_, count_;
};

}  // namespace silo
