// The CVODE plant: one 0.1 s control period (the thesis's ts) with a new rotor
// command each period (so the integrator restarts, as in closed loop), drag and
// motor lag on.  Arg 1: CVODE restarts at each command change (the default); 0: it
// steps on across the change (PlantOptions::restart_on_command).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>

#include "problems/freeflyer/configurations.hpp"
#include "sim/plant.hpp"

namespace {

void plant_step(benchmark::State& state, const std::string& config) {
  ocplab::sim::PlantOptions options;
  options.restart_on_command = state.range(0) != 0;
  const auto assembly = ocplab::problems::freeflyer::configuration_by_name(config);
  ocplab::sim::State13 x0 = ocplab::sim::State13::Zero();
  x0[6] = 1.0;
  x0.segment<3>(3) << 0.1, -0.05, 0.02;
  ocplab::sim::Plant plant = ocplab::sim::Plant::from_assembly(assembly, x0, {}, options);
  std::vector<double> rpm(static_cast<std::size_t>(plant.num_inputs()));
  long k = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < rpm.size(); ++i) rpm[i] = 3000.0 * std::sin(0.1 * static_cast<double>(k) + static_cast<double>(i));
    plant.set_commands(rpm);
    const auto status = plant.advance(0.1);
    if (!status.ok()) state.SkipWithError("plant step failed");
    ++k;
  }
  const ocplab::sim::PlantCounters& c = plant.counters();
  state.counters["error_test_fails_per_tick"] = static_cast<double>(c.error_test_fails) / static_cast<double>(c.advances);
  state.counters["steps_per_tick"] = static_cast<double>(c.steps) / static_cast<double>(c.advances);
}

/// Hover-like closed-loop commands: 50 ms ticks, small commands that change sign often
/// (a reversing rotor brakes through zero: the motor lag's one jump), on the formation
/// (12 rotors).  Arg as in plant_step.
void plant_hover(benchmark::State& state) {
  ocplab::sim::PlantOptions options;
  options.restart_on_command = state.range(0) != 0;
  const auto assembly = ocplab::problems::freeflyer::configuration_by_name("formation");
  ocplab::sim::State13 x0 = ocplab::sim::State13::Zero();
  x0[6] = 1.0;
  ocplab::sim::Plant plant = ocplab::sim::Plant::from_assembly(assembly, x0, {}, options);
  std::vector<double> rpm(static_cast<std::size_t>(plant.num_inputs()), 0.0);
  std::uint64_t lcg = 12345;
  const auto uniform = [&lcg] {  // deterministic, the same sequence in both variants
    lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(lcg >> 11) * 0x1.0p-53 - 0.5;
  };
  for (auto _ : state) {
    for (double& c : rpm) c = 0.7 * c + 1000.0 * uniform();
    plant.set_commands(rpm);
    const auto status = plant.advance(0.05);
    if (!status.ok()) state.SkipWithError("plant step failed");
  }
  const ocplab::sim::PlantCounters& k = plant.counters();
  state.counters["error_test_fails_per_tick"] = static_cast<double>(k.error_test_fails) / static_cast<double>(k.advances);
  state.counters["steps_per_tick"] = static_cast<double>(k.steps) / static_cast<double>(k.advances);
}

}  // namespace

BENCHMARK(plant_hover)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(plant_step, single, std::string("single"))->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(plant_step, formation, std::string("formation"))->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
