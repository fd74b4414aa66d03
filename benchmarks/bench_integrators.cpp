// RK4 over one 0.1 s interval (the thesis's ts), with and without sensitivities
// (variational with the free-flyer's analytic Jacobian, and AD through RK4).
#include <benchmark/benchmark.h>

#include "integrators/rk4.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"

namespace {

using ocplab::problems::freeflyer::configuration_by_name;
using ocplab::problems::freeflyer::FreeFlyerModel;

struct Fixture {
  Fixture(const std::string& config, int substeps,
          ocplab::integrators::Sensitivities sens = ocplab::integrators::Sensitivities::automatic)
      : assembly(configuration_by_name(config)),
        model(FreeFlyerModel::for_assembly(assembly)),
        p(model.parameters(assembly)),
        rk4(model, {.substeps = substeps, .sensitivities = sens}),
        x(Eigen::VectorXd::Zero(13)),
        u(Eigen::VectorXd::Constant(model.nu(), 0.3)),
        xn(13),
        a(13, 13),
        b(13, model.nu()) {
    x << 0.1, -0.2, 0.3, 0.05, 0.0, -0.1, 0.9, 0.1, -0.3, 0.2, 0.2, -0.1, 0.05;
    x.segment<4>(6).normalize();
  }
  ocplab::problems::freeflyer::RigidAssembly assembly;
  FreeFlyerModel model;
  std::vector<double> p;
  ocplab::integrators::Rk4 rk4;
  Eigen::VectorXd x, u, xn;
  Eigen::MatrixXd a, b;
};

void rk4_step(benchmark::State& state, const std::string& config) {
  Fixture f(config, static_cast<int>(state.range(0)));
  for (auto _ : state) {
    f.rk4.step(f.x, f.u, f.p, 0.1, f.xn);
    benchmark::DoNotOptimize(f.xn.data());
  }
}

void rk4_sensitivities(benchmark::State& state, const std::string& config) {
  Fixture f(config, static_cast<int>(state.range(0)));
  for (auto _ : state) {
    f.rk4.step_with_sensitivities(f.x, f.u, f.p, 0.1, f.xn, f.a, f.b);
    benchmark::DoNotOptimize(f.a.data());
  }
}

/// The same with AD through the RK4 code (the path of models without an analytic Jacobian).
void rk4_sensitivities_ad(benchmark::State& state, const std::string& config) {
  Fixture f(config, static_cast<int>(state.range(0)), ocplab::integrators::Sensitivities::ad);
  for (auto _ : state) {
    f.rk4.step_with_sensitivities(f.x, f.u, f.p, 0.1, f.xn, f.a, f.b);
    benchmark::DoNotOptimize(f.a.data());
  }
}

}  // namespace

BENCHMARK_CAPTURE(rk4_step, single, std::string("single"))->ArgName("substeps")->Arg(1)->Arg(2);
BENCHMARK_CAPTURE(rk4_step, formation, std::string("formation"))->ArgName("substeps")->Arg(1)->Arg(2);
BENCHMARK_CAPTURE(rk4_sensitivities, single, std::string("single"))->ArgName("substeps")->Arg(1)->Arg(2);
BENCHMARK_CAPTURE(rk4_sensitivities, formation, std::string("formation"))->ArgName("substeps")->Arg(1)->Arg(2);
BENCHMARK_CAPTURE(rk4_sensitivities_ad, single, std::string("single"))->ArgName("substeps")->Arg(1)->Arg(2);
BENCHMARK_CAPTURE(rk4_sensitivities_ad, formation, std::string("formation"))->ArgName("substeps")->Arg(1)->Arg(2);
BENCHMARK_MAIN();
