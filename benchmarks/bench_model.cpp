// Free-flyer prediction model: evaluation and AD Jacobian, single and formation.
#include <benchmark/benchmark.h>

#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"

namespace {

using ocplab::problems::freeflyer::configuration_by_name;
using ocplab::problems::freeflyer::FreeFlyerModel;

struct Fixture {
  explicit Fixture(const std::string& config)
      : assembly(configuration_by_name(config)),
        model(FreeFlyerModel::for_assembly(assembly)),
        p(model.parameters(assembly)),
        x(Eigen::VectorXd::Zero(13)),
        u(Eigen::VectorXd::Constant(model.nu(), 0.3)),
        xdot(13),
        fx(13, 13),
        fu(13, model.nu()) {
    x << 0.1, -0.2, 0.3, 0.05, 0.0, -0.1, 0.9, 0.1, -0.3, 0.2, 0.2, -0.1, 0.05;
    x.segment<4>(6).normalize();
  }
  ocplab::problems::freeflyer::RigidAssembly assembly;
  FreeFlyerModel model;
  std::vector<double> p;
  Eigen::VectorXd x, u, xdot;
  Eigen::MatrixXd fx, fu;
};

void model_eval(benchmark::State& state, const std::string& config) {
  Fixture f(config);
  for (auto _ : state) {
    f.model.evaluate(f.x, f.u, f.p, f.xdot);
    benchmark::DoNotOptimize(f.xdot.data());
  }
}

void model_jacobian(benchmark::State& state, const std::string& config) {
  Fixture f(config);
  for (auto _ : state) {
    f.model.jacobian(f.x, f.u, f.p, f.xdot, f.fx, f.fu);
    benchmark::DoNotOptimize(f.fx.data());
  }
}

}  // namespace

BENCHMARK_CAPTURE(model_eval, single, std::string("single"));
BENCHMARK_CAPTURE(model_eval, formation, std::string("formation"));
BENCHMARK_CAPTURE(model_jacobian, single, std::string("single"));
BENCHMARK_CAPTURE(model_jacobian, formation, std::string("formation"));
BENCHMARK_MAIN();
