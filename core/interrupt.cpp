#include "core/interrupt.hpp"

#include <atomic>

namespace ocplab::core {
namespace {
std::atomic<InterruptCheck> g_check{nullptr};
thread_local const std::atomic<bool>* t_stop = nullptr;
}  // namespace

InterruptCheck set_interrupt_check(InterruptCheck check) { return g_check.exchange(check); }

void set_thread_stop_flag(const std::atomic<bool>* flag) { t_stop = flag; }

void interruption_point() {
  if (t_stop != nullptr) {
    if (t_stop->load(std::memory_order_relaxed)) throw Interrupted{};
    return;
  }
  if (const InterruptCheck check = g_check.load(std::memory_order_relaxed)) check();
}

}  // namespace ocplab::core
