// Threads that never make things worse (docs/reliability.md, "Threads on a shared machine").
// A step gives bitwise the same result whatever the thread count, so the count may change between any
// two steps. On a machine whose cores another job holds, a parallel step can cost several times a
// serial one (each barrier waits for a thread the scheduler has put aside). The governor runs the
// steps in blocks, each on one thread count, times them, and keeps the faster of 1 and all threads;
// now and then it runs one block on the other count to see whether the machine has changed. A probe
// that confirms the choice doubles the wait before the next one, so an idle machine pays ~1 %.
#pragma once

#include <cmath>

namespace silo {

class ThreadGovernor {
 public:
  static constexpr long block_steps = 100;  // a block holds about one neighbour rebuild
  static constexpr long first_wait = 4, longest_wait = 64;  // blocks between probes

  // `threads`: all the threads the run may use; `adaptive` false keeps them (benchmarks).
  void reset(int threads, bool adaptive) {
    *this = ThreadGovernor();
    all_ = threads;
    adaptive_ = adaptive && threads > 1;
    choice_ = threads;
  }

  // The thread count for the step about to start (a block starts when the last one is full).
  int threads() {
    if (in_block_ == 0) current_ = choose();
    return current_;
  }

  // The step just run took `seconds` on threads().
  void record(double seconds) {
    block_seconds_ += seconds;
    if (++in_block_ < block_steps) return;
    const int k = current_ == 1 ? 0 : 1;
    per_step_[k] = block_seconds_ / block_steps;
    steps_[k] += block_steps;
    in_block_ = 0;
    block_seconds_ = 0;
    if (!adaptive_) return;
    if (probing_) {
      probing_ = false;
      const int faster = per_step_[0] < per_step_[1] ? 1 : all_;
      wait_ = faster == choice_ ? std::min(2 * wait_, longest_wait) : first_wait;
      choice_ = faster;
      since_probe_ = 0;
    } else {
      ++since_probe_;
    }
  }

  // Steps run so far on 1 thread and on all of them.
  long serial_steps() const { return steps_[0]; }
  long parallel_steps() const { return steps_[1]; }
  int all_threads() const { return all_; }
  bool adaptive() const { return adaptive_; }

 private:
  int choose() {
    if (!adaptive_) return all_;
    // The first two blocks measure both counts; later, a probe when the wait is over.
    if (std::isnan(per_step_[1])) return all_;
    if (std::isnan(per_step_[0]) || since_probe_ >= wait_) {
      probing_ = true;
      return choice_ == 1 ? all_ : 1;
    }
    return choice_;
  }

  int all_ = 1, choice_ = 1, current_ = 1;
  bool adaptive_ = false, probing_ = false;
  long in_block_ = 0, since_probe_ = 0, wait_ = first_wait;
  double block_seconds_ = 0;
  double per_step_[2] = {NAN, NAN};  // seconds per step of the last block on 1 thread and on all
  long steps_[2] = {0, 0};
};

}  // namespace silo
