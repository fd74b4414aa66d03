#include "core/interrupt.hpp"

#include <atomic>

namespace ocplab::core {
namespace {
std::atomic<InterruptCheck> g_check{nullptr};
}  // namespace

InterruptCheck set_interrupt_check(InterruptCheck check) { return g_check.exchange(check); }

void interruption_point() {
  if (const InterruptCheck check = g_check.load(std::memory_order_relaxed)) check();
}

}  // namespace ocplab::core
