// The machine's own ceilings, for the step's roofline (docs/performance.md, "The floor"): memory and
// cache bandwidth (a triad, a[i] = b[i] + s c[i], per working-set size, 1 and 2 threads), load
// latency (a dependent chase through a random cycle of cache lines, per size), the arithmetic peak
// (independent multiplies and adds on vector lanes, unfused as in the solver), the vector division and
// square root rates, the core's clock and the most instructions a cycle it retires on a mix like the
// passes'. No library; the best of several repetitions.
//
//   build/bin/bench_machine            # key=value lines, one measurement each
//
// Bandwidth counts what the triad's source reads and writes (24 bytes an element: STREAM's
// convention; a write-allocating cache moves 32).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <random>
#include <vector>

namespace {

double seconds() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// GB/s of the triad over arrays of n doubles each (3 n in use), summed over `threads` threads that each
// run it on arrays of their own (first touched by that thread): the ceiling of one core's caches, or
// of the cores together, without a fork or a barrier inside the timed passes.
double triad_gbs(size_t n, int threads) {
  const long passes = std::max<long>(5, (long)(2e9 / (24.0 * n)));  // ~0.2 s at 10 GB/s, at least 5
  double best = 1e30;
  for (int rep = 0; rep < 5; ++rep) {
    double slowest = 0;
#pragma omp parallel num_threads(threads) reduction(max : slowest)
    {
      std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
      const double s = 0.5;
#pragma omp barrier
      const double t0 = seconds();
      for (long p = 0; p < passes; ++p) {
        for (size_t i = 0; i < n; ++i) a[i] = b[i] + s * c[i];
        b[p % n] += 1e-300;  // each pass reads what the last one left: no pass can be skipped
      }
      slowest = seconds() - t0;
      volatile double sink = a[n / 2];
      (void)sink;
    }
    best = std::min(best, slowest);
  }
  return 24.0 * n * passes * threads / best / 1e9;
}

// ns per load of a dependent chase through `bytes` of cache lines in one random cycle.
double chase_ns(size_t bytes) {
  constexpr size_t line = 64 / sizeof(size_t);  // one index a cache line
  const size_t lines = std::max<size_t>(2, bytes / 64);
  std::vector<size_t> order(lines);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin() + 1, order.end(), std::mt19937_64(42));
  std::vector<size_t> next(lines * line);
  for (size_t k = 0; k < lines; ++k) next[order[k] * line] = order[(k + 1) % lines] * line;
  const long loads = 20000000;
  double best = 1e30;
  size_t at = 0;
  for (int rep = 0; rep < 3; ++rep) {
    const double t0 = seconds();
    for (long k = 0; k < loads; ++k) at = next[at];
    best = std::min(best, seconds() - t0);
  }
  volatile size_t sink = at;
  (void)sink;
  return best / loads * 1e9;
}

// Operations per second (G/s) of one core's vector multiply and add: 32 independent accumulators of
// x = x a + b, a multiply and an add (2 operations: built, like the solver, with -ffp-contract=off, so
// never fused), which the compiler puts on vector lanes; one copy per instruction set.
[[gnu::target_clones("avx512f", "avx2", "default")]] double muladd_gops() {
  constexpr int k = 32;
  double x[k], a = 0.999999, b = 1e-7;
  for (int j = 0; j < k; ++j) x[j] = 1.0 + j * 1e-3;
  const long iterations = 50000000;
  double best = 1e30;
  for (int rep = 0; rep < 3; ++rep) {
    const double t0 = seconds();
    for (long i = 0; i < iterations; ++i) {
#pragma omp simd
      for (int j = 0; j < k; ++j) x[j] = x[j] * a + b;
    }
    best = std::min(best, seconds() - t0);
  }
  double sum = 0;
  for (int j = 0; j < k; ++j) sum += x[j];
  volatile double sink = sum;
  (void)sink;
  return 2.0 * k * iterations / best / 1e9;
}

// Operations per second (G/s) of one core's vector division or square root: 32 independent
// chains, x = a / (x + b) or x = sqrt(x + b), on vector lanes (the law's divisions and roots).
template <bool Sqrt>
[[gnu::target_clones("avx512f", "avx2", "default")]] double divsqrt_gops() {
  constexpr int k = 32;
  double x[k];
  const double a = 0.75, b = 0.5;
  for (int j = 0; j < k; ++j) x[j] = 1.0 + j * 1e-3;
  const long iterations = 5000000;
  double best = 1e30;
  for (int rep = 0; rep < 3; ++rep) {
    const double t0 = seconds();
    for (long i = 0; i < iterations; ++i) {
#pragma omp simd
      for (int j = 0; j < k; ++j) x[j] = Sqrt ? std::sqrt(x[j] + b) : a / (x[j] + b);
    }
    best = std::min(best, seconds() - t0);
  }
  double sum = 0;
  for (int j = 0; j < k; ++j) sum += x[j];
  volatile double sink = sum;
  (void)sink;
  return (double)k * iterations / best / 1e9;
}

// The core's clock (GHz): a chain of dependent integer adds, one cycle each on any x86-64 core; the
// loop's own counter and branch run beside it. The instruction rate below is read against it.
double clock_ghz() {
  const long iterations = 20000000;
  double best = 1e30;
  uint64_t x = 0;
  for (int rep = 0; rep < 5; ++rep) {
    const double t0 = seconds();
    for (long i = 0; i < iterations; ++i) asm volatile(".rept 32\n\tadd $1, %0\n\t.endr" : "+r"(x));
    best = std::min(best, seconds() - t0);
  }
  volatile uint64_t sink = x;
  (void)sink;
  return 32.0 * iterations / best / 1e9;
}

// Instructions per cycle the core sustains at best on a mix like the passes' (docs/performance.md,
// "Instructions"): independent integer adds, loads from the L1 cache and scalar double adds, four of
// each in a group, none waiting on another; the loop's counter and branch counted too.
double peak_ipc(double ghz) {
  const long iterations = 5000000;
  double best = 1e30;
  uint64_t a = 1, b = 2, c = 3, d = 4;
  double f0 = 1, f1 = 2, f2 = 3, f3 = 4;
  const double add = 1e-9;
  const uint64_t memory[4] = {5, 6, 7, 8};
  for (int rep = 0; rep < 5; ++rep) {
    const double t0 = seconds();
    for (long i = 0; i < iterations; ++i) {
      uint64_t t0r, t1r, t2r, t3r;
      asm volatile(
          ".rept 16\n\t"
          "add $1, %[a]\n\tadd $1, %[b]\n\tadd $1, %[c]\n\tadd $1, %[d]\n\t"
          "mov %[m0], %[t0]\n\tmov %[m1], %[t1]\n\tmov %[m2], %[t2]\n\tmov %[m3], %[t3]\n\t"
          "addsd %[s], %[f0]\n\taddsd %[s], %[f1]\n\taddsd %[s], %[f2]\n\taddsd %[s], %[f3]\n\t"
          ".endr"
          : [a] "+r"(a), [b] "+r"(b), [c] "+r"(c), [d] "+r"(d), [t0] "=&r"(t0r), [t1] "=&r"(t1r), [t2] "=&r"(t2r),
            [t3] "=&r"(t3r), [f0] "+x"(f0), [f1] "+x"(f1), [f2] "+x"(f2), [f3] "+x"(f3)
          : [m0] "m"(memory[0]), [m1] "m"(memory[1]), [m2] "m"(memory[2]), [m3] "m"(memory[3]), [s] "x"(add));
    }
    best = std::min(best, seconds() - t0);
  }
  volatile double sink = (double)(a + b + c + d) + f0 + f1 + f2 + f3;
  (void)sink;
  // 16 groups of 12, and the loop's increment, compare and branch (about 2 after fusion).
  return (16.0 * 12 + 2) * iterations / best / (ghz * 1e9);
}

}  // namespace

int main() {
  std::printf("# bench_machine: %d OpenMP threads available\n", omp_get_max_threads());
  // working sets of one thread (3 arrays together): 24 KB (L1), 384 KB (L2), 6 MB and 24 MB (L3),
  // 768 MB (memory); with 2 threads each has its own of that size
  for (size_t bytes : {24u << 10, 384u << 10, 6u << 20, 24u << 20, 768u << 20}) {
    const size_t n = bytes / 24;
    for (int threads : {1, 2})
      std::printf("triad_GBs working_set_bytes=%zu threads=%d value=%.2f\n", bytes, threads, triad_gbs(n, threads));
  }
  for (size_t bytes : {16u << 10, 256u << 10, 4u << 20, 16u << 20, 64u << 20, 512u << 20})
    std::printf("latency_ns working_set_bytes=%zu value=%.2f\n", bytes, chase_ns(bytes));
  std::printf("muladd_Gops threads=1 value=%.2f\n", muladd_gops());
  std::printf("div_Gops threads=1 value=%.3f\n", divsqrt_gops<false>());
  std::printf("sqrt_Gops threads=1 value=%.3f\n", divsqrt_gops<true>());
  const double ghz = clock_ghz();
  std::printf("clock_GHz threads=1 value=%.3f\n", ghz);
  std::printf("peak_instructions_per_cycle threads=1 value=%.2f\n", peak_ipc(ghz));
  return 0;
}
