#include "core/neighbour.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "base/errors.hpp"
#include "core/settings.hpp"

namespace silo {

CoreSettings& core_settings() {
  static CoreSettings settings;
  return settings;
}
long parallel_threshold() { return core_settings().parallel_threshold; }
void set_parallel_threshold(long grains) { core_settings().parallel_threshold = grains; }

CellGrid::CellGrid(double x_min, double x_max, double y_min, double y_max, double cutoff) {
  x0 = x_min;
  y0 = y_min;
  Ly = y_max - y_min;
  nx = std::max(1, (int)std::floor((x_max - x_min) / cutoff));
  ny = (int)std::floor(Ly / cutoff);
  if (ny < 3)
    throw InputError("recirculation: the periodic box (height " + std::to_string(Ly) +
                     ") must be at least three neighbour cells (" + std::to_string(cutoff) + ") tall");
  cx = (x_max - x_min) / nx;
  cy = Ly / ny;
}

int CellGrid::cell_x(double x) const {
  double f = (x - x0) / cx;
  if (!(f >= 0)) return 0;  // also catches NaN
  return f >= nx ? nx - 1 : (int)f;
}

int CellGrid::cell_y(double y) const {
  double f = (y - y0) / cy;
  if (!(f >= 0)) return 0;
  return f >= ny ? ny - 1 : (int)f;
}

void NeighbourList::sort_order(const CellGrid& grid, const Grains& g, const std::vector<uint32_t>& index_of_id,
                               std::vector<uint32_t>& order) {
  const size_t n = g.size();
  count_.assign(grid.count() + 1, 0);
  for (size_t k = 0; k < n; ++k) ++count_[grid.cell(g.pos.x(k), g.pos.y(k)) + 1];
  for (int c = 0; c < grid.count(); ++c) count_[c + 1] += count_[c];
  order.resize(n);
  // Walking the grains in id order makes the layout a function of the positions alone.
  for (size_t id = 0; id < n; ++id) {
    uint32_t k = index_of_id[id];
    order[count_[grid.cell(g.pos.x(k), g.pos.y(k))]++] = k;
  }
}

namespace {

// What a grain's scan finds: each candidate is written, and kept (counted) where it passes its test,
// without a branch on the test, which is as often true as not.
struct Found {
  std::vector<uint32_t> v;
  size_t used = 0;
  void room(size_t n) {
    if (used + n > v.size()) v.resize(2 * (used + n));
  }
  void keep(uint32_t m, bool yes) { v[used] = m, used += yes; }
};

// Keeps each m of the 3x3 cells around (x, y) for which test(m) holds.
template <class Test>
inline void scan_nearby(const CellGrid& grid, const std::vector<uint32_t>& cell_start,
                        const std::vector<uint32_t>& in_cell, double x, double y, Found& found, Test&& test) {
  const int cx = grid.cell_x(x), cy = grid.cell_y(y);
  for (int dy = -1; dy <= 1; ++dy) {
    const int yy = (cy + dy + grid.ny) % grid.ny;
    for (int xx = std::max(0, cx - 1); xx <= std::min(grid.nx - 1, cx + 1); ++xx) {
      const int c = yy * grid.nx + xx;
      found.room(cell_start[c + 1] - cell_start[c]);
      for (uint32_t e = cell_start[c]; e < cell_start[c + 1]; ++e) found.keep(in_cell[e], test(in_cell[e]));
    }
  }
}

inline bool within(const CellGrid& grid, double dx, double dy, double dz, double reach) {
  dy = grid.wrap_dy(dy);
  return dx * dx + dy * dy + dz * dz < reach * reach;
}

// Compressed lists: entries [start[k], start[k+1]) of `out` are what scan(k, found) keeps for grain
// k, sorted by `less`. One scan a grain, into its thread's buffer (the scan is the build's cost: the
// distance tests of every grain in the 3x3 cells); then a prefix sum, and each thread copies its grains'
// runs into place. Both loops are one static schedule in one region, so a thread's buffer holds the
// grains it copies, in order; the lists are the same whatever the thread count.
template <class Scan, class Less>
void build_lists(long n, Scan&& scan, Less&& less, std::vector<uint32_t>& start, std::vector<uint32_t>& out) {
  const long threshold = parallel_threshold();
  start.assign(n + 1, 0);
#pragma omp parallel if (n >= threshold)
  {
    Found found;
    found.v.resize(12 * (size_t)(n / omp_get_num_threads() + 1));  // ~5 kept a grain, and a cell's room
#pragma omp for schedule(static)
    for (long k = 0; k < n; ++k) {
      const size_t c0 = found.used;
      scan(k, found);
      start[k + 1] = (uint32_t)(found.used - c0);
    }
#pragma omp single
    {
      for (long k = 0; k < n; ++k) start[k + 1] += start[k];
      out.resize(start[n]);
    }
    size_t f = 0;
#pragma omp for schedule(static)
    for (long k = 0; k < n; ++k) {
      const uint32_t e0 = start[k], e1 = start[k + 1];
      std::copy(found.v.begin() + f, found.v.begin() + f + (e1 - e0), out.begin() + e0);
      f += e1 - e0;
      std::sort(out.begin() + e0, out.begin() + e1, less);
    }
  }
}

}  // namespace

void NeighbourList::build(const CellGrid& grid, const Grains& g, double skin) {
  const long n = (long)g.size(), threshold = parallel_threshold();
  // Grains are sorted by cell, so a cell's grains are a contiguous run.
  cell_start_.assign(grid.count() + 1, 0);
  for (long k = 0; k < n; ++k) ++cell_start_[grid.cell(g.pos.x(k), g.pos.y(k)) + 1];
  for (int c = 0; c < grid.count(); ++c) cell_start_[c + 1] += cell_start_[c];
  in_cell_.resize(n);
  for (long k = 0; k < n; ++k) in_cell_[k] = (uint32_t)k;

  auto scan = [&](long k, Found& found) {
    const double xk = g.pos.x(k), yk = g.pos.y(k), zk = g.pos.z(k), rk = g.radius[k] + skin;
    scan_nearby(grid, cell_start_, in_cell_, xk, yk, found, [&](uint32_t m) {
      return ((long)m != k) & within(grid, xk - g.pos.x(m), yk - g.pos.y(m), zk - g.pos.z(m), rk + g.radius[m]);
    });
  };

  build_lists(n, scan, [&](uint32_t a, uint32_t b) { return g.id[a] < g.id[b]; }, start, partner);
  // Partners of lower id come first in each list, those of higher id (our pairs) after them.
  higher.resize(n);
#pragma omp parallel for schedule(static) if (n >= threshold)
  for (long k = 0; k < n; ++k)
    higher[k] = (uint32_t)(std::partition_point(partner.begin() + start[k], partner.begin() + start[k + 1],
                                                [&](uint32_t m) { return g.id[m] < g.id[k]; }) -
                           partner.begin());
  std::vector<uint32_t>& pair_start = count_;
  pair_start.assign(n + 1, 0);
  for (long k = 0; k < n; ++k) pair_start[k + 1] = pair_start[k] + (start[k + 1] - higher[k]);
  const uint32_t npairs = pair_start[n];
  pair_i.resize(npairs);
  pair_j.resize(npairs);
  entry_pair.resize(start[n]);
#pragma omp parallel for schedule(static) if (n >= threshold)
  for (long k = 0; k < n; ++k) {
    const uint32_t nlow_k = higher[k] - start[k];
    for (uint32_t q = start[k]; q < start[k + 1]; ++q) {
      const uint32_t m = partner[q];
      if (g.id[m] > g.id[k]) {
        const uint32_t p = pair_start[k] + (q - start[k] - nlow_k);
        entry_pair[q] = p;
        pair_i[p] = (uint32_t)k;
        pair_j[p] = m;
      } else {
        // Our place in the partner's list, which is sorted by id.
        auto first = partner.begin() + start[m], last = partner.begin() + start[m + 1];
        auto it = std::lower_bound(first, last, g.id[k], [&](uint32_t a, int64_t id) { return g.id[a] < id; });
        const uint32_t nlow_m = higher[m] - start[m];
        entry_pair[q] = pair_start[m] + (uint32_t)(it - first) - nlow_m;
      }
    }
  }
  // The tiles' pairs, and each grain's cross pairs: those of its lower-id partners in another tile.
  const long ntiles = (n + tile_grains - 1) / tile_grains;
  tile_pair.resize(ntiles + 1);
  for (long t = 0; t <= ntiles; ++t) tile_pair[t] = pair_start[std::min(t * tile_grains, n)];
  std::vector<uint32_t> crossing(n + 1, 0);  // per grain k, at k + 1: its cross pairs
  auto crosses = [&](long k, uint32_t q) { return partner[q] / tile_grains != k / tile_grains; };
#pragma omp parallel for schedule(static) if (n >= threshold)
  for (long k = 0; k < n; ++k)
    for (uint32_t q = start[k]; q < higher[k]; ++q) crossing[k + 1] += crosses(k, q);
  cross_grain.clear();
  cross_start.assign(1, 0);
  for (long k = 0; k < n; ++k)
    if (crossing[k + 1]) cross_grain.push_back((uint32_t)k), cross_start.push_back(cross_start.back() + crossing[k + 1]);
  cross_pair.resize(cross_start.back());
#pragma omp parallel for schedule(static) if (n >= threshold)
  for (long c = 0; c < (long)cross_grain.size(); ++c) {
    const long k = cross_grain[c];
    uint32_t e = cross_start[c];
    for (uint32_t q = start[k]; q < higher[k]; ++q)
      if (crosses(k, q)) cross_pair[e++] = entry_pair[q];
  }
}

void NeighbourList::bin_fixed(const CellGrid& grid, FixedGrains& f) const {
  const size_t nb = f.size();
  f.cell_start.assign(grid.count() + 1, 0);
  for (size_t b = 0; b < nb; ++b) ++f.cell_start[grid.cell(f.pos.x(b), f.pos.y(b)) + 1];
  for (int c = 0; c < grid.count(); ++c) f.cell_start[c + 1] += f.cell_start[c];
  std::vector<uint32_t> fill(f.cell_start.begin(), f.cell_start.end() - 1);
  f.in_cell.resize(nb);
  for (size_t b = 0; b < nb; ++b) f.in_cell[fill[grid.cell(f.pos.x(b), f.pos.y(b))]++] = (uint32_t)b;
}

void NeighbourList::build_fixed(const CellGrid& grid, const Grains& g, const FixedGrains& f, double skin) {
  const long n = (long)g.size();
  auto scan = [&](long k, Found& found) {
    const double xk = g.pos.x(k), yk = g.pos.y(k), zk = g.pos.z(k), reach = g.radius[k] + f.radius + skin;
    scan_nearby(grid, f.cell_start, f.in_cell, xk, yk, found,
                [&](uint32_t b) { return within(grid, xk - f.pos.x(b), yk - f.pos.y(b), zk - f.pos.z(b), reach); });
  };
  build_lists(n, scan, std::less<uint32_t>(), fixed_start, fixed_bump);
}

}  // namespace silo
