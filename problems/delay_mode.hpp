#pragma once
// When a new command takes effect after its tick (scenario simulation.delay, the
// closed loop's ClosedLoopOptions::delay): one enum and one name table for both.
#include "core/option_table.hpp"

namespace ocplab::problems {

/// After the measured feedback time, after a constant delay_s, or at the tick itself.
enum class DelayMode { measured, constant, zero };
/// measured | constant | zero.
const core::EnumTable<DelayMode>& delay_table();

}  // namespace ocplab::problems
