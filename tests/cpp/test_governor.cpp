// The thread governor's policy (solver/src/base/thread_governor.hpp) on made-up timings: it keeps all
// threads while they are faster, moves to one thread when the machine is busy, comes back when the
// machine is free again, and probes less often while its choice holds.
#include <gtest/gtest.h>

#include <vector>

#include "base/thread_governor.hpp"

using silo::ThreadGovernor;

namespace {
// Runs `blocks` blocks; a step costs serial_cost on 1 thread and parallel_cost on all. Returns the
// thread count of each block.
std::vector<int> run(ThreadGovernor& g, int blocks, double serial_cost, double parallel_cost) {
  std::vector<int> used;
  for (int b = 0; b < blocks; ++b) {
    int t = 0;
    for (long s = 0; s < ThreadGovernor::block_steps; ++s) {
      t = g.threads();
      g.record(t == 1 ? serial_cost : parallel_cost);
    }
    used.push_back(t);
  }
  return used;
}
int count(const std::vector<int>& v, int threads) {
  int n = 0;
  for (int t : v) n += t == threads;
  return n;
}
}  // namespace

TEST(ThreadGovernor, AnIdleMachineKeepsAllThreadsAndProbesRarely) {
  ThreadGovernor g;
  g.reset(2, true);
  const auto used = run(g, 400, 1.0, 0.52);  // two threads 1.9x faster
  EXPECT_EQ(used[0], 2);
  EXPECT_EQ(used[1], 1) << "the second block measures one thread";
  // Probes of one thread after waits of 4, 8, 16, 32, 64, 64 ... blocks: 1 + 7 in the first 400.
  EXPECT_LE(count(used, 1), 9);
  EXPECT_GE(count(used, 1), 5);
  EXPECT_EQ(g.serial_steps() + g.parallel_steps(), 400 * ThreadGovernor::block_steps);
}

TEST(ThreadGovernor, ABusyMachineMovesToOneThreadAndBackWhenItIsFree) {
  ThreadGovernor g;
  g.reset(2, true);
  auto busy = run(g, 100, 1.0, 4.0);  // another job on the cores: parallel steps 4x slower
  EXPECT_GE(count(busy, 1), 90) << "one thread for nearly all blocks while the cores are busy";
  auto free_again = run(g, 100, 1.0, 0.52);
  EXPECT_GE(count(std::vector<int>(free_again.begin() + 70, free_again.end()), 2), 28)
      << "all threads again once the other job has gone";
}

TEST(ThreadGovernor, FixedThreadsNeverSwitch) {
  ThreadGovernor g;
  g.reset(2, false);
  EXPECT_EQ(count(run(g, 50, 1.0, 4.0), 2), 50);
  ThreadGovernor one;
  one.reset(1, true);
  EXPECT_EQ(count(run(one, 50, 1.0, 4.0), 1), 50);
}
