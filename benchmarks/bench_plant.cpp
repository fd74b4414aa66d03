// The CVODE plant: one 0.1 s control period (the thesis's ts) with a new rotor
// command each period (so the integrator restarts, as in closed loop), drag and
// motor lag on.
#include <benchmark/benchmark.h>

#include <cmath>

#include "problems/freeflyer/configurations.hpp"
#include "sim/plant.hpp"

namespace {

void plant_step(benchmark::State& state, const std::string& config) {
  const auto assembly = ocplab::problems::freeflyer::configuration_by_name(config);
  ocplab::sim::State13 x0 = ocplab::sim::State13::Zero();
  x0[6] = 1.0;
  x0.segment<3>(3) << 0.1, -0.05, 0.02;
  ocplab::sim::Plant plant = ocplab::sim::Plant::from_assembly(assembly, x0);
  std::vector<double> rpm(static_cast<std::size_t>(plant.num_inputs()));
  long k = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < rpm.size(); ++i) rpm[i] = 3000.0 * std::sin(0.1 * static_cast<double>(k) + static_cast<double>(i));
    plant.set_commands(rpm);
    const auto status = plant.advance(0.1);
    if (!status.ok()) state.SkipWithError("plant step failed");
    ++k;
  }
}

}  // namespace

BENCHMARK_CAPTURE(plant_step, single, std::string("single"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(plant_step, formation, std::string("formation"))->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
