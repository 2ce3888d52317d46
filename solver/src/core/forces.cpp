// The force passes of one step: the pair pass (the law on vector lanes, its forces summed per grain),
// then one visit per grain (those sums, gravity, the obstacle's bumps, the surfaces). Each grain's force
// is summed in a fixed order (its tile's pairs in pair order, then its cross pairs by partner id:
// NeighbourList's tiles; gravity, bumps by index, then the surfaces in the scene's order), and each pass
// is a loop whose iterations (tiles, grains) are independent, so the result is bitwise the same for
// any thread count. Where a contact is (the geometry: a record, contact_law.hpp)
// and what force it gives (the law) are apart; law::join, one function, joins them for pairs, bumps
// and surfaces alike. The laws are typed once, when the scene is assembled (LawsOf).
#include <algorithm>
#include <cmath>
#include <string_view>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "law/contact_law.hpp"
#include "core/settings.hpp"
#include "core/simulation.hpp"

namespace silo {

namespace {

// The pair pass by tiles (NeighbourList), each in blocks: each block's listed pairs are tested for
// touching first (the centres' distance against the reach, as the law's record computes it), and only
// the touching ones are copied into contiguous lanes (structure of arrays) with the rest of their record;
// the contact law runs over those lanes with no gathers, so that it vectorises, and its forces and
// histories are written back to the pairs' slots, the forces also summed into the grains' sums (the visit
// read them through an index before: 20.4 -> 10.0 ns a grain, the pair pass 23.1 -> 27.4;
// docs/performance.md). A pair apart gets what the law's blend gives it (join: zero force, torque lever
// and history) without the law: in the paper's steady flow about half the listed pairs are apart with
// smooth walls, three quarters with rough ones (bench states: 1.44 and 0.72 touching pairs a grain of
// 2.61 listed). Every lane does the scalar law's IEEE operations: the same bits, whatever the vector
// width or the thread count.
constexpr int lanes = 64;  // a block's lanes stay in the L1 cache
static_assert(lanes <= 64, "a block's pairs are the bits of one word (Simulation::pair_answered_)");

// One copy per instruction set, picked when the program loads (law_copy() below names it; silo
// --version prints it); every copy gives the same bits (no fused multiply-adds: -ffp-contract=off).
#define SILO_COPIES_PER_ISA [[gnu::target_clones("avx512f", "avx2", "default")]]
enum Lane { RX, RY, RZ, REACH, ME, RE, DVX, DVY, DVZ, LX, LY, LZ, SX, SY, SZ, FX, FY, FZ, NX, NY, NZ, OVERLAP, lane_fields };
struct alignas(64) PairLanes {
  double a[lane_fields][lanes];
  uint32_t slot[lanes], i[lanes], j[lanes];  // lane k: the block's pair slot[k], grains i and j
};

// The test of a block's listed pairs, 8 at a time, where the CPU has AVX-512 (pair_test_copy()): each
// pair's two centres and radii are two 32-byte loads of the centres' copy (Simulation::centre_radius_),
// transposed into lanes, and the touching pairs are packed with compress in registers. GCC makes neither
// from the scalar loop in pair_pass, which does the same operations and is the path elsewhere. On this
// machine 8 gathers per 8 pairs were slower than the scalar loop; these loads are not (docs/performance.md).
#if defined(__x86_64__)
#define SILO_PAIR_TEST_AVX512 1
// GCC 12 reports its own intrinsics' _mm512_undefined_* (in the casts) as maybe uninitialized.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// Grains g[0..8)'s (x, y, z, R) rows of `rows` as four vectors, lane k grain g[k].
[[gnu::target("avx512f"), gnu::always_inline]] inline void columns8(const double* rows, const uint32_t* g, __m512d& X,
                                                                     __m512d& Y, __m512d& Z, __m512d& R) {
#define SILO_ROW(k) _mm256_loadu_pd(rows + 4 * (size_t)g[k])
  const __m512d t0 = _mm512_insertf64x4(_mm512_castpd256_pd512(SILO_ROW(0)), SILO_ROW(2), 1);
  const __m512d t1 = _mm512_insertf64x4(_mm512_castpd256_pd512(SILO_ROW(1)), SILO_ROW(3), 1);
  const __m512d t2 = _mm512_insertf64x4(_mm512_castpd256_pd512(SILO_ROW(4)), SILO_ROW(6), 1);
  const __m512d t3 = _mm512_insertf64x4(_mm512_castpd256_pd512(SILO_ROW(5)), SILO_ROW(7), 1);
#undef SILO_ROW
  const __m512d u0 = _mm512_unpacklo_pd(t0, t1), u1 = _mm512_unpackhi_pd(t0, t1);  // x0 x1 z0 z1 x2 x3 z2 z3
  const __m512d u2 = _mm512_unpacklo_pd(t2, t3), u3 = _mm512_unpackhi_pd(t2, t3);  // x4 x5 z4 z5 x6 x7 z6 z7
  X = _mm512_shuffle_f64x2(u0, u2, 0x88);  // 128-bit lanes 0 and 2 of u0, then of u2
  Z = _mm512_shuffle_f64x2(u0, u2, 0xdd);  // lanes 1 and 3
  Y = _mm512_shuffle_f64x2(u1, u3, 0x88);
  R = _mm512_shuffle_f64x2(u1, u3, 0xdd);
}

// The block's n listed pairs (grains pi[l], pj[l]) tested; the touching ones' centres' distance, reach,
// slot and grains in the first m lanes, m returned. The scalar loop's operations: the minimum image
// (CellGrid::wrap_dy), then sphere_sphere's test.
[[gnu::target("avx512f")]] int touching_avx512(const uint32_t* pi, const uint32_t* pj, int n, const double* centres,
                                               double Ly, PairLanes& L) {
  auto& a = L.a;
  const __m512d half = _mm512_set1_pd(0.5 * Ly), minus_half = _mm512_set1_pd(-0.5 * Ly), ly = _mm512_set1_pd(Ly);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  uint32_t tail_i[8], tail_j[8];
  int m = 0;
  for (int l = 0; l < n; l += 8) {
    const int c = std::min(8, n - l);
    const __mmask8 listed = __mmask8((1u << c) - 1);
    const uint32_t *I = pi + l, *J = pj + l;
    if (c < 8) {  // the block's last pairs: the lanes past n read grain 0 and are masked out
      for (int k = 0; k < 8; ++k) tail_i[k] = k < c ? I[k] : 0, tail_j[k] = k < c ? J[k] : 0;
      I = tail_i, J = tail_j;
    }
    __m512d Xi, Yi, Zi, Ri, Xj, Yj, Zj, Rj;
    columns8(centres, I, Xi, Yi, Zi, Ri);
    columns8(centres, J, Xj, Yj, Zj, Rj);
    const __m512d rx = _mm512_sub_pd(Xi, Xj), rz = _mm512_sub_pd(Zi, Zj);
    __m512d ry = _mm512_sub_pd(Yi, Yj);
    const __mmask8 above = _mm512_cmp_pd_mask(ry, half, _CMP_GT_OQ), below = _mm512_cmp_pd_mask(ry, minus_half, _CMP_LT_OQ);
    ry = _mm512_mask_sub_pd(ry, above, ry, ly);
    ry = _mm512_mask_add_pd(ry, below, ry, ly);
    const __m512d reach = _mm512_add_pd(Ri, Rj);
    const __m512d rr = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(rx, rx), _mm512_mul_pd(ry, ry)), _mm512_mul_pd(rz, rz));
    const __mmask8 touch = _mm512_mask_cmp_pd_mask(listed, rr, _mm512_mul_pd(reach, reach), _CMP_LT_OQ);
    // m <= l: the 8 lanes stored end within the block's.
    _mm512_storeu_pd(&a[RX][m], _mm512_maskz_compress_pd(touch, rx));
    _mm512_storeu_pd(&a[RY][m], _mm512_maskz_compress_pd(touch, ry));
    _mm512_storeu_pd(&a[RZ][m], _mm512_maskz_compress_pd(touch, rz));
    _mm512_storeu_pd(&a[REACH][m], _mm512_maskz_compress_pd(touch, reach));
#define SILO_PACK(out, v) \
  _mm256_storeu_si256((__m256i*)(out), _mm512_castsi512_si256(_mm512_maskz_compress_epi32(touch, _mm512_castsi256_si512(v))))
    SILO_PACK(&L.slot[m], _mm256_add_epi32(lane, _mm256_set1_epi32(l)));
    SILO_PACK(&L.i[m], _mm256_loadu_si256((const __m256i*)I));
    SILO_PACK(&L.j[m], _mm256_loadu_si256((const __m256i*)J));
#undef SILO_PACK
    m += __builtin_popcount(touch);
  }
  return m;
}
#pragma GCC diagnostic pop
#endif

// The law on the first n lanes (all touching, so the caller counts them): the history SX.. in, the force
// FX.., n x F_t NX.., the history SX.. and the overlap out. One copy per instruction set.
template <class Law, bool Friction>
SILO_COPIES_PER_ISA void law_on_lanes(const Law& law_in, double dt, int n, PairLanes& L) {
  using law::V3;
  auto& a = L.a;
  const Law law = law_in;  // a local: nothing the loop stores can alias it
#pragma GCC ivdep
  for (int l = 0; l < n; ++l) {
    const V3 s0 = Friction ? V3{a[SX][l], a[SY][l], a[SZ][l]} : V3{0, 0, 0};
    const V3 lever = Friction ? V3{a[LX][l], a[LY][l], a[LZ][l]} : V3{0, 0, 0};
    law::ContactPoint record;
    const bool touch = law::sphere_sphere<Friction>(V3{a[RX][l], a[RY][l], a[RZ][l]}, a[REACH][l],
                                                    V3{a[DVX][l], a[DVY][l], a[DVZ][l]}, lever, a[ME][l],
                                                    Law::uses_radius ? a[RE][l] : 0.0, record);
    const law::Contact c = law::join<Friction>(law, touch, record, s0, dt);
    a[FX][l] = c.f.force.x, a[FY][l] = c.f.force.y, a[FZ][l] = c.f.force.z;
    if (Friction) {
      a[NX][l] = c.f.n_cross_ft.x, a[NY][l] = c.f.n_cross_ft.y, a[NZ][l] = c.f.n_cross_ft.z;
      a[SX][l] = c.shear.x, a[SY][l] = c.shear.y, a[SZ][l] = c.shear.z;
    }
    a[OVERLAP][l] = c.overlap;
  }
}

// What one contact adds to a grain: the force, the torque (-R n x F_t, R the grain's radius), and
// the tallies (a contact counted, the worst overlap). Bumps and surfaces alike.
template <bool Friction>
[[gnu::always_inline]] inline void add_contact(const law::Contact& c, double R, Vec3& f, Vec3& t, long& contacts,
                                               double& worst) {
  f = f + law::eigen(c.f.force);
  if (Friction) t = t - R * law::eigen(c.f.n_cross_ft);
  ++contacts;
  worst = std::max(worst, c.overlap);
}

// One grain (index k, centre x, radius R, mass m) against one surface: where they touch (the
// surface's geometry, the record), the law (the join), the history (zero while apart), the force,
// torque and tallies added. Returns whether they touch. Grains not touching are the most: the
// geometry first, the grain's motion only where there is a contact.
// With Moving, the surface moves at `surface_velocity`: the grain's velocity relative to it is what
// the record takes (a still surface: the grain's own, untouched).
template <class Law, class Kind, bool Moving = false>
[[gnu::always_inline]] inline bool surface_term(const Law& law, const Kind& shape, bool friction, double* history,
                                                const Grains& g, long k, const Vec3& x, double R, double m, bool open,
                                                double dt, Vec3& f, Vec3& t, long& contacts, double& worst,
                                                const Vec3& surface_velocity = Vec3::Zero()) {
  SurfaceContact c;
  if (!shape.contact(x, R, open, c)) {
    if (friction) history[3 * k] = history[3 * k + 1] = history[3 * k + 2] = 0;
    return false;
  }
  const Vec3 v = Moving ? Vec3(g.vel.get(k) - surface_velocity) : g.vel.get(k);
  if (friction) {
    double* h = history + 3 * k;
    const law::Contact j =
        law::join<true>(law, true, surface_record<true>(c, R, v, g.omega.get(k), m), law::V3{h[0], h[1], h[2]}, dt);
    h[0] = j.shear.x, h[1] = j.shear.y, h[2] = j.shear.z;
    add_contact<true>(j, R, f, t, contacts, worst);
  } else {
    const law::Contact j = law::join<false>(law, true, surface_record<false>(c, R, v, Vec3::Zero(), m),
                                            law::V3{0, 0, 0}, dt);
    add_contact<false>(j, R, f, t, contacts, worst);
  }
  return true;
}

// f(0), f(1), ... f(N-1) as compile-time constants.
template <class F, size_t... I>
[[gnu::always_inline]] inline void unrolled(F&& f, std::index_sequence<I...>) {
  (f(std::integral_constant<size_t, I>{}), ...);
}

}  // namespace

template <class Law, bool Friction>
void Simulation::pair_pass(size_t) {
  const long ntiles = nl_.tile_pair.empty() ? 0 : (long)nl_.tile_pair.size() - 1, T = NeighbourList::tile_grains;
  const Law law = std::get<LawsOf<Law>>(laws_).grains;
  const double dt = scene_.integration.dt;
  const bool keep = keep_pair_forces_;
  const bool vector_test = std::string_view(pair_test_copy()) == "avx512f";
  // After a rebuild any slot may hold a history (the carry): every pair apart is zeroed once.
  if (pair_answered_.empty()) {
    tile_block_.assign(ntiles + 1, 0);
    for (long t = 0; t < ntiles; ++t)
      tile_block_[t + 1] = tile_block_[t] + (nl_.tile_pair[t + 1] - nl_.tile_pair[t] + lanes - 1) / lanes;
    pair_answered_.assign(tile_block_[ntiles], ~uint64_t(0));
  }
  long contacts = 0;
  double worst = 0;
#pragma omp parallel if (parallel_) reduction(+ : contacts) reduction(max : worst)
  {
    PairLanes L;
    auto& a = L.a;
    double sink[6] = {};  // where a cross pair's second grain's share goes: that grain gathers it from the slots
    double* const sum_f = pair_sum_force_.v.data();
    double* const sum_t = pair_sum_torque_.v.data();
#pragma omp for schedule(static)
    for (long t = 0; t < ntiles; ++t) {
      const long p1 = nl_.tile_pair[t + 1];
      for (long b = tile_block_[t], q0 = nl_.tile_pair[t]; q0 < p1; ++b, q0 += lanes) {
        const int n = (int)std::min<long>(lanes, p1 - q0);
        // Which pairs touch, packed into the first m lanes without a branch (a pair apart is overwritten).
        int m = 0;
#ifdef SILO_PAIR_TEST_AVX512
        if (vector_test) m = touching_avx512(&nl_.pair_i[q0], &nl_.pair_j[q0], n, centre_radius_.data(), grid_.Ly, L);
        else
#endif
        for (int l = 0; l < n; ++l) {
          const uint32_t i = nl_.pair_i[q0 + l], j = nl_.pair_j[q0 + l];
          const law::V3 r{g_.pos.x(i) - g_.pos.x(j), grid_.wrap_dy(g_.pos.y(i) - g_.pos.y(j)), g_.pos.z(i) - g_.pos.z(j)};
          const double reach = g_.radius[i] + g_.radius[j];
          a[RX][m] = r.x, a[RY][m] = r.y, a[RZ][m] = r.z, a[REACH][m] = reach;
          L.slot[m] = (uint32_t)l, L.i[m] = i, L.j[m] = j;
          m += law::dot(r, r) < reach * reach;  // sphere_sphere's test, the same operations
        }
        // The rest of the touching pairs' records.
        for (int k = 0; k < m; ++k) {
          const uint32_t i = L.i[k], j = L.j[k];
          const double R_i = g_.radius[i], R_j = g_.radius[j];
          a[ME][k] = 1.0 / (g_.inv_mass[i] + g_.inv_mass[j]);
          if (Law::uses_radius) a[RE][k] = R_i * R_j / (R_i + R_j);
          a[DVX][k] = g_.vel.x(i) - g_.vel.x(j);
          a[DVY][k] = g_.vel.y(i) - g_.vel.y(j);
          a[DVZ][k] = g_.vel.z(i) - g_.vel.z(j);
          if (Friction) {
            a[LX][k] = R_i * g_.omega.x(i) + R_j * g_.omega.x(j);
            a[LY][k] = R_i * g_.omega.y(i) + R_j * g_.omega.y(j);
            a[LZ][k] = R_i * g_.omega.z(i) + R_j * g_.omega.z(j);
            const Vec3 s0 = pair_shear_.get(q0 + L.slot[k]);
            a[SX][k] = s0.x(), a[SY][k] = s0.y(), a[SZ][k] = s0.z();
          }
        }
        law_on_lanes<Law, Friction>(law, dt, m, L);
        contacts += m;
        // Apart: what the law's blend gives (zero); touching: the law's answer. A pair apart whose slots
        // the last pass left zero is not written again: only those that touched then (bit l of the block's
        // word) are zeroed. (Without keep, a touching pair's force slot that nothing reads may hold an
        // older answer until the pair parts.)
        double* force = &pair_force_.x(q0);
        double* nxft = Friction ? &pair_nxft_.x(q0) : nullptr;
        double* shear = Friction ? &pair_shear_.x(q0) : nullptr;
        uint64_t touching = 0;
        for (int k = 0; k < m; ++k) touching |= uint64_t(1) << L.slot[k];
        const uint64_t listed = n == lanes ? ~uint64_t(0) : (uint64_t(1) << n) - 1;
        for (uint64_t parted = pair_answered_[b] & ~touching & listed; parted; parted &= parted - 1) {
          const long o = 3L * __builtin_ctzll(parted);
          force[o] = force[o + 1] = force[o + 2] = 0;
          if (Friction) nxft[o] = nxft[o + 1] = nxft[o + 2] = 0, shear[o] = shear[o + 1] = shear[o + 2] = 0;
        }
        pair_answered_[b] = touching;
        // Each answer to its slot, and to the sums in pair order: the force on the first grain, the reaction
        // on the second (f - F == f + (-1 F) exactly), the torque -R n x F_t on each. A cross pair's second
        // grain's share goes to the sink, without a branch (that grain gathers it from the slot, below).
        for (int k = 0; k < m; ++k) {
          const long o = 3L * L.slot[k];
          const uint32_t i = L.i[k], j = L.j[k];
          const bool ours = (long)j / T == t;
          const double Fx = a[FX][k], Fy = a[FY][k], Fz = a[FZ][k];
          const bool slot = keep || !ours;  // the slot's force is read by the cross gather and snapshots alone
          if (slot) force[o] = Fx, force[o + 1] = Fy, force[o + 2] = Fz;
          double* fi = sum_f + 3L * i;
          double* fj = ours ? sum_f + 3L * j : sink;
          fi[0] += Fx, fi[1] += Fy, fi[2] += Fz;
          fj[0] -= Fx, fj[1] -= Fy, fj[2] -= Fz;
          if (Friction) {
            const double Nx = a[NX][k], Ny = a[NY][k], Nz = a[NZ][k], R_i = g_.radius[i], R_j = g_.radius[j];
            if (slot) nxft[o] = Nx, nxft[o + 1] = Ny, nxft[o + 2] = Nz;
            shear[o] = a[SX][k], shear[o + 1] = a[SY][k], shear[o + 2] = a[SZ][k];
            double* ti = sum_t + 3L * i;
            double* tj = ours ? sum_t + 3L * j : sink + 3;
            ti[0] -= R_i * Nx, ti[1] -= R_i * Ny, ti[2] -= R_i * Nz;
            tj[0] -= R_j * Nx, tj[1] -= R_j * Ny, tj[2] -= R_j * Nz;
          }
          worst = std::max(worst, a[OVERLAP][k]);
        }
      }
    }
    // Then each cross pair's reaction on its second grain, from the slots, in partner id order.
#pragma omp for schedule(static)
    for (long c = 0; c < (long)nl_.cross_grain.size(); ++c) {
      const uint32_t k = nl_.cross_grain[c];
      const double R = g_.radius[k];
      Vec3 f = pair_sum_force_.get(k), tq = pair_sum_torque_.get(k);
      for (uint32_t e = nl_.cross_start[c]; e < nl_.cross_start[c + 1]; ++e) {
        const uint32_t p = nl_.cross_pair[e];
        f -= pair_force_.get(p);
        if (Friction) tq -= R * pair_nxft_.get(p);
      }
      pair_sum_force_.set(k, f);
      if (Friction) pair_sum_torque_.set(k, tq);
    }
  }
  contacts_ += contacts;
  max_overlap_ = std::max(max_overlap_, worst);
  pair_forces_kept_ = keep;
}

// The visit's blocks: grains visited by one call of visit_block (the call, through the loader's pick of
// the copy, is paid once a block).
constexpr long visit_grains = 64;
// The silo's faces, its front and rear walls: the first two of SiloWalls.
constexpr size_t faces = 2;

// One thread's visit: the laws and the surfaces, typed once a pass, and its tallies.
template <class Law>
struct GrainVisit {
  static constexpr size_t S = std::tuple_size_v<SiloWalls>;
  Law bump_law{};
  Law laws[S]{};
  bool friction[S] = {};
  double* history[S] = {};
  SiloWalls walls;
  bool open = false;
  double gravity = 0, dt = 0, Rb = 0;
  long contacts = 0;
  double worst = 0;
};

// The rest of a force evaluation, one visit per grain: the pair pass's sums, gravity, the obstacle's
// bumps (by index), then, with Walls, the silo's five surfaces in their order (front, rear, left, right,
// base), their kinds known to the compiler (SiloWalls).
template <class Law, bool PairTorque, bool Rotation, bool Obstacle, bool ObstacleFriction, bool Walls>
void Simulation::grain_pass(size_t) {
  const LawsOf<Law>& typed = std::get<LawsOf<Law>>(laws_);
  GrainVisit<Law> setup;
  constexpr size_t S = GrainVisit<Law>::S;
  if (Obstacle) setup.bump_law = typed.bumps;
  // With Walls, the silo's five surfaces in this visit too (kinds known: SiloWalls), in their order.
  if (Walls) {
    setup.walls = kinds_of<SiloWalls>(surfaces_, std::make_index_sequence<S>{});
    for (size_t s = 0; s < S; ++s) {
      setup.laws[s] = typed.surfaces[s];
      setup.friction[s] = effects_.surface_friction[s];
      setup.history[s] = setup.friction[s] ? surface_shear_[s].v.data() : nullptr;
    }
  }
  setup.open = outlet_open_;
  setup.gravity = scene_.gravity, setup.dt = scene_.integration.dt, setup.Rb = bumps_.radius;
  const long nb = ((long)g_.size() + visit_grains - 1) / visit_grains;
  long contacts = 0;
  double worst = 0;
#pragma omp parallel if (parallel_) reduction(+ : contacts) reduction(max : worst)
  {
    GrainVisit<Law> v = setup;
#pragma omp for schedule(static)
    for (long b = 0; b < nb; ++b) visit_block<Law, PairTorque, Rotation, Obstacle, ObstacleFriction, Walls>(v, b);
    contacts += v.contacts;
    worst = std::max(worst, v.worst);
  }
  contacts_ += contacts;
  max_overlap_ = std::max(max_overlap_, worst);
}

// The visit of the grains of block b. One copy per instruction set: on this machine the avx512f copy's
// visit is 12-17 % faster than the x86-64 baseline's (measured, docs/performance.md).
#ifdef SILO_ONE_VISIT_COPY  // the sanitizer build (CMakeLists.txt says why)
#define SILO_VISIT_COPIES
#else
#define SILO_VISIT_COPIES SILO_COPIES_PER_ISA
#endif
template <class Law, bool PairTorque, bool Rotation, bool Obstacle, bool ObstacleFriction, bool Walls>
SILO_VISIT_COPIES void Simulation::visit_block(GrainVisit<Law>& v, long b) {
  constexpr size_t S = GrainVisit<Law>::S;
  const long k0 = b * visit_grains, k1 = std::min<long>(k0 + visit_grains, (long)g_.size());
  const double dt = v.dt, Rb = v.Rb;
  long& contacts = v.contacts;
  double& worst = v.worst;
  for (long k = k0; k < k1; ++k) {
    // The pair pass's sums: the grain's pairs (read and zeroed).
    Vec3 f = pair_sum_force_.get(k), t = PairTorque ? pair_sum_torque_.get(k) : Vec3::Zero();
    pair_sum_force_.zero(k);
    if (PairTorque) pair_sum_torque_.zero(k);
    const double R = g_.radius[k], m = g_.mass[k];
    f.y() -= m * v.gravity;
    if constexpr (Obstacle) {
      // Against a fixed grain, m_e is the grain's own mass.
      const uint32_t b0 = nl_.fixed_start[k], b1 = nl_.fixed_start[k + 1];
      if (b0 != b1) {
        const Vec3 x = g_.pos.get(k), u = g_.vel.get(k), w = ObstacleFriction ? g_.omega.get(k) : Vec3::Zero();
        const double R_e = Law::uses_radius ? R * Rb / (R + Rb) : 0.0;  // the grain and any bump
        Vec3 fb = Vec3::Zero(), tb = Vec3::Zero();
        for (uint32_t e = b0; e < b1; ++e) {
          const uint32_t bump = nl_.fixed_bump[e];
          const Vec3 r(x.x() - bumps_.pos.x(bump), grid_.wrap_dy(x.y() - bumps_.pos.y(bump)), x.z() - bumps_.pos.z(bump));
          // The bump neither moves nor spins (its terms kept: -0 + 0 is +0, the same bits as ever).
          const law::V3 zero{0, 0, 0};
          const law::V3 lever = ObstacleFriction ? R * law::v3(w) + Rb * zero : zero;
          law::ContactPoint record;
          const bool touch = law::sphere_sphere<ObstacleFriction>(law::v3(r), R + Rb, law::v3(u) - zero, lever, m, R_e, record);
          const law::Contact c = law::join<ObstacleFriction>(
              v.bump_law, touch, record, ObstacleFriction ? law::v3(fixed_shear_.get(e)) : law::V3{0, 0, 0}, dt);
          if (touch) add_contact<ObstacleFriction>(c, R, fb, tb, contacts, worst);
          if (ObstacleFriction) fixed_shear_.set(e, law::eigen(c.shear));  // zero if the contact is open
        }
        f = f + fb;
        if (ObstacleFriction) t = t + tb;
      }
    }
    if constexpr (Walls) {
      const Vec3 x = g_.pos.get(k);
      const unsigned near = near_walls_[k];  // a surface not near cannot touch: nothing to add, its history zero
      unrolled(  // each surface's term inlined (GCC would otherwise call the largest, the base's)
          [&](auto s) __attribute__((always_inline)) {
            if (s < faces || near >> s & 1u)
              surface_term(v.laws[s], std::get<s>(v.walls), v.friction[s], v.history[s], g_, k, x, R, m, v.open, dt, f,
                           t, contacts, worst);
          },
          std::make_index_sequence<S>{});
    }
    g_.force.set(k, f);
    if (Rotation) g_.torque.set(k, t);
  }
}

// Which of the silo's left and right walls and base each grain may touch before the next rebuild. Until
// then no grain moves more than rebuild_drift() from where it is now (step(): the rebuild's criterion), so
// a grain whose clearance from a surface exceeds R + that drift does not touch it: the visit skips it, and its
// history against it (zero while apart, what surface_term writes at every visit) is zeroed here, once. The
// margin, a millionth of a grain, covers the rounding of the criterion and of the gaps; a NaN position
// counts as near. The faces, the front and rear walls, are near nearly every grain of a quasi-2D silo,
// and not all: a test of their bit would be one more mispredicted branch (measured), so the visit tests
// them always.
void Simulation::find_near_walls() {
  constexpr size_t S = std::tuple_size_v<SiloWalls>;
  static_assert(S <= 8, "one bit a surface in a byte");
  const SiloWalls walls = kinds_of<SiloWalls>(surfaces_, std::make_index_sequence<S>{});
  const double drift = rebuild_drift(), margin = 1e-6 * scene_.grains.diameter_max;
  const long n = (long)g_.size();
  near_walls_.resize(n);
#pragma omp parallel for schedule(static) if (parallel_)
  for (long k = 0; k < n; ++k) {
    const Vec3 x = g_.pos.get(k);
    const double reach = g_.radius[k] + drift + margin;
    unsigned near = 0;
    unrolled(
        [&](auto s) {
          if constexpr (s < faces) return;
          using Kind = std::tuple_element_t<s, SiloWalls>;
          // y is the periodic axis (CellGrid): a plane across it is at its minimum image.
          const double clear = std::get<s>(walls).clearance(x, [&](double d) { return Kind::axis == 1 ? grid_.wrap_dy(d) : d; });
          if (!(clear > reach)) near |= 1u << s;
          else if (effects_.surface_friction[s]) surface_shear_[s].zero(k);
        },
        std::make_index_sequence<S>{});
    near_walls_[k] = (uint8_t)near;
  }
}

// One surface against every grain: the generic pass, for any surface kind and law, where the
// surfaces are not the silo's five (grain_pass takes those). A frictional surface keeps one history
// per grain (zero while they do not touch); a frictionless one none.
template <class Law, class Kind, bool Friction, bool Moving>
void Simulation::surface_pass(size_t index) {
  const Surface& surface = surfaces_[index];
  // A moving surface where it is now, at the time of this force evaluation (after the drift).
  const Kind shape(Moving ? surface.at(time()) : surface.shape);
  const Vec3 velocity = Moving ? surface.velocity(time()) : Vec3::Zero();
  const Law law = std::get<LawsOf<Law>>(laws_).surfaces[index];
  const long n = (long)g_.size();
  const double dt = scene_.integration.dt;
  const bool open = outlet_open_;
  double* history = Friction ? surface_shear_[index].v.data() : nullptr;
  long contacts = 0;
  double worst = 0;
#pragma omp parallel for schedule(static) if (parallel_) reduction(+ : contacts) reduction(max : worst)
  for (long k = 0; k < n; ++k) {
    Vec3 f = g_.force.get(k), t = Friction ? g_.torque.get(k) : Vec3::Zero();
    if (surface_term<Law, Kind, Moving>(law, shape, Friction, history, g_, k, g_.pos.get(k), g_.radius[k], g_.mass[k],
                                        open, dt, f, t, contacts, worst, velocity)) {
      g_.force.set(k, f);
      if (Friction) g_.torque.set(k, t);
    }
  }
  contacts_ += contacts;
  max_overlap_ = std::max(max_overlap_, worst);
}

// The first half-kick and the drift of a step. With Carry, the last step's second half-kick is done
// first, in the same loop (v + h a + h a: the same operations as two separate loops, one pass).
template <bool Rotation, bool Carry>
bool Simulation::kick_drift() {
  const long n = (long)g_.size();
  const double dt = scene_.integration.dt, h = 0.5 * dt;
  const double exit_y = scene_.recirculation.exit_y, Ly = grid_.Ly, top = exit_y + Ly;
  double disp2 = 0;
  int64_t dm = 0, dc = 0;
  int bad = 0;
#pragma omp parallel for schedule(static) if (parallel_) reduction(max : disp2) reduction(+ : dm, dc) reduction(| : bad)
  for (long k = 0; k < n; ++k) {
    const double im = g_.inv_mass[k];
    const double ax = h * g_.force.x(k) * im, ay = h * g_.force.y(k) * im, az = h * g_.force.z(k) * im;
    double vx = g_.vel.x(k), vy = g_.vel.y(k), vz = g_.vel.z(k);
    if (Carry) vx += ax, vy += ay, vz += az;
    vx += ax, vy += ay, vz += az;
    g_.vel.x(k) = vx, g_.vel.y(k) = vy, g_.vel.z(k) = vz;
    if (Rotation) {
      const double ii = g_.inv_inertia[k];
      const double bx = h * g_.torque.x(k) * ii, by = h * g_.torque.y(k) * ii, bz = h * g_.torque.z(k) * ii;
      double wx = g_.omega.x(k), wy = g_.omega.y(k), wz = g_.omega.z(k);
      if (Carry) wx += bx, wy += by, wz += bz;
      g_.omega.x(k) = wx + bx, g_.omega.y(k) = wy + by, g_.omega.z(k) = wz + bz;
    }
    const double y_old = g_.pos.y(k);
    const double x = g_.pos.x(k) + dt * vx, z = g_.pos.z(k) + dt * vz;
    double y = y_old + dt * vy;
    // Net mass through the outlet plane, downward positive, in exact fixed point.
    if ((y_old >= 0) != (y >= 0)) {
      const int64_t q = std::llround(g_.mass[k] / mass_quantum);
      if (y < 0) dm += q, ++dc;
      else dm -= q, --dc;
    }
    // Recirculation: below exit_y, re-enter at the top with the same velocity.
    if (y < exit_y) y += Ly;
    else if (y >= top) y -= Ly;
    g_.pos.x(k) = x, g_.pos.y(k) = y, g_.pos.z(k) = z;
    double* c = &centre_radius_[4 * k];  // the pair pass's copy (its radius set at the rebuild)
    c[0] = x, c[1] = y, c[2] = z;
    const double dx = x - reference_.x(k), dy = grid_.wrap_dy(y - reference_.y(k)), dz = z - reference_.z(k);
    disp2 = std::max(disp2, dx * dx + dy * dy + dz * dz);
    bad |= !std::isfinite(x + y + z + vx + vy + vz);
  }
  outflow_fixed_ += dm;
  outflow_count_ += dc;
  max_displacement2_ = disp2;
  return !bad;
}

template <bool Rotation>
void Simulation::kick() {
  const long n = (long)g_.size();
  const double h = 0.5 * scene_.integration.dt;
#pragma omp parallel for schedule(static) if (parallel_)
  for (long k = 0; k < n; ++k) {
    const double im = g_.inv_mass[k];
    g_.vel.x(k) += h * g_.force.x(k) * im;
    g_.vel.y(k) += h * g_.force.y(k) * im;
    g_.vel.z(k) += h * g_.force.z(k) * im;
    if (Rotation) {
      const double ii = g_.inv_inertia[k];
      g_.omega.x(k) += h * g_.torque.x(k) * ii;
      g_.omega.y(k) += h * g_.torque.y(k) * ii;
      g_.omega.z(k) += h * g_.torque.z(k) * ii;
    }
  }
}

// The pass for one surface: specialised on its orientation where it is a coordinate plane (the
// silo's walls and base), the generic Plane otherwise.
template <class Law>
Simulation::SurfacePass Simulation::surface_pass_for(const Plane& p, bool friction, bool moving) {
  auto pass = [&](auto kind) -> SurfacePass {
    using Kind = typename decltype(kind)::type;
    if (moving) return friction ? &Simulation::surface_pass<Law, Kind, true, true> : &Simulation::surface_pass<Law, Kind, false, true>;
    return friction ? &Simulation::surface_pass<Law, Kind, true, false> : &Simulation::surface_pass<Law, Kind, false, false>;
  };
  // The first of the silo's kinds that is this plane, else the generic Plane.
  SurfacePass found = nullptr;
  std::apply([&](auto... kind) { ((found = found ? found : is_kind<decltype(kind)>(p) ? pass(LawTag<decltype(kind)>{}) : nullptr), ...); },
             SiloWalls{});
  return found ? found : pass(LawTag<Plane>{});
}

template <class Law>
void Simulation::assemble_for() {
  const Effects& e = effects_;
  // The laws, typed once: the grains', the bumps', each surface's.
  LawsOf<Law> typed{make_law<Law>(scene_.contact), scene_.obstacle ? make_law<Law>(scene_.obstacle->law) : Law{}, {}};
  for (const Surface& sf : surfaces_) typed.surfaces.push_back(make_law<Law>(sf.law));
  laws_ = std::move(typed);
  force_passes_.clear();
  pass_names_ = {e.grain_friction ? "grain-grain (frictional)" : "grain-grain (frictionless)",
                 std::string("gather, gravity") +
                     (e.obstacle ? (e.obstacle_friction ? ", obstacle (frictional)" : ", obstacle (frictionless)") : "")};
  force_passes_.push_back({e.grain_friction ? &Simulation::pair_pass<Law, true> : &Simulation::pair_pass<Law, false>, 0});
  // The silo's own walls and base are folded into the per-grain visit; any other surfaces get a pass each.
  // A moving surface (a vibrating base) takes the generic passes: the still silo's folded visit is
  // left exactly as it is (a still base costs nothing).
  const bool any_moving = std::any_of(e.surface_moving.begin(), e.surface_moving.end(), [](bool b) { return b; });
  const bool silo_walls = fold_silo_walls() && !any_moving &&
                          are_kinds<SiloWalls>(surfaces_, std::make_index_sequence<std::tuple_size_v<SiloWalls>>{});
  folded_walls_ = silo_walls;
  // The grain pass this scene needs: PairTorque, Rotation, Obstacle, ObstacleFriction, Walls.
#define SILO_GRAIN_PASS(pt, rot)                                                                                       \
  (silo_walls ? (!e.obstacle            ? &Simulation::grain_pass<Law, pt, rot, false, false, true>                   \
                 : e.obstacle_friction ? &Simulation::grain_pass<Law, pt, rot, true, true, true>                      \
                                       : &Simulation::grain_pass<Law, pt, rot, true, false, true>)                    \
              : (!e.obstacle            ? &Simulation::grain_pass<Law, pt, rot, false, false, false>                  \
                 : e.obstacle_friction ? &Simulation::grain_pass<Law, pt, rot, true, true, false>                     \
                                       : &Simulation::grain_pass<Law, pt, rot, true, false, false>))
  force_passes_.push_back({e.grain_friction ? SILO_GRAIN_PASS(true, true)
                           : e.rotation    ? SILO_GRAIN_PASS(false, true)
                                           : SILO_GRAIN_PASS(false, false),
                           0});
#undef SILO_GRAIN_PASS
  for (size_t k = 0; k < surfaces_.size(); ++k) {
    const std::string name = e.surface_names[k] + (e.surface_friction[k] ? "" : " (frictionless)");
    if (silo_walls) {
      pass_names_.back() += (k ? ", " : ", surfaces ") + name;
      continue;
    }
    pass_names_.push_back("surface " + name);
    force_passes_.push_back({surface_pass_for<Law>(surfaces_[k].shape, e.surface_friction[k], e.surface_moving[k]), k});
  }
  pass_seconds_.assign(force_passes_.size(), 0.0);
  if (e.rotation) {
    kick_drift_ = &Simulation::kick_drift<true, false>;
    kick_carry_drift_ = &Simulation::kick_drift<true, true>;
    kick_ = &Simulation::kick<true>;
  } else {
    kick_drift_ = &Simulation::kick_drift<false, false>;
    kick_carry_drift_ = &Simulation::kick_drift<false, true>;
    kick_ = &Simulation::kick<false>;
  }
}

void Simulation::assemble() {
  if (!with_law_type(scene_.contact.law, [&](auto tag) { assemble_for<typename decltype(tag)::type>(); }))
    throw InputError(scene_.source + ": contact.law: no law called '" + scene_.contact.law + "'");
}

// The loader's pick among SILO_COPIES_PER_ISA's copies: the newest instruction set of its list that
// the CPU has ("default" is the x86-64 baseline, SSE2).
const char* law_copy() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") ? "avx512f" : __builtin_cpu_supports("avx2") ? "avx2" : "sse2";
}

const char* pair_test_copy() {
#ifdef SILO_PAIR_TEST_AVX512
  static const bool cpu = (__builtin_cpu_init(), __builtin_cpu_supports("avx512f"));
  if (cpu && core_settings().vector_pair_test) return "avx512f";
#endif
  return "scalar";
}

const char* visit_copy() {
#ifdef SILO_ONE_VISIT_COPY
  return "sse2";
#else
  return law_copy();
#endif
}

}  // namespace silo
