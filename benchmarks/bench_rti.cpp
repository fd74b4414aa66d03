// The real-time iteration on QPs of the free-flyer NMPC: the waypoint step of
// Fig. 6.4 (1 m along y) for the single vehicle (step.yaml) and the formation
// with payload (formation_transport.yaml, 12 inputs), captured a few steps into
// the maneuver (the input bounds are active).  Names: <family>/<config>/N:<N>;
// single and formation keep the hard barrier on the scenario's surface (the QPs
// of docs/benchmarks.md), formation_soft has the shipped controller's soft
// barrier (l1 1000, l2 100) and its 4 mm back-off.
//   rti_feedback     feedback(x0) alone (x0 embedding, Riccati sweep, checks, update)
//   rti_preparation  prepare() alone (linearization, active-set factorization)
//   rti_iteration    prepare() + feedback()
//   qp_structured    the captured QP by the Riccati interior point method (cold)
//   qp_condensed     the same QP condensed and solved densely (the thesis's scheme)
//   ipm_in_loop      30 ticks with every feedback an interior point solve, cold or warm
// Phases are timed manually around the measured call so that restoring the
// captured guess between iterations is not counted.
#include <benchmark/benchmark.h>

#include <chrono>
#include <map>
#include <memory>

#include "backends/qp/condensed_qp.hpp"
#include "backends/qp/structured_ipm.hpp"
#include "backends/rti/rti_sqp.hpp"
#include "integrators/rk4.hpp"
#include "problems/scenario.hpp"

namespace {

namespace rti = ocplab::backends::rti;
namespace qp = ocplab::qp;
using Clock = std::chrono::steady_clock;

struct Snapshot {
  std::unique_ptr<ocplab::core::Ocp> ocp;
  std::unique_ptr<rti::RtiSqp> solver;
  ocplab::core::Trajectory guess;
  Eigen::VectorXd x, u;
  qp::OcpQp qp;  // the QP of the captured step, x0 embedded
};

const char* scenario_of(const std::string& config) { return config == "single" ? "step" : "formation_transport"; }
// formation_soft: the shipped controller's soft barrier (l1 1000, l2 100) and its 4 mm back-off;
// single and formation: the hard barrier on the scenario's surface (the QPs of docs/benchmarks.md).
bool soft_config(const std::string& config) { return config == "formation_soft"; }

Snapshot& snapshot(const std::string& config, int horizon) {
  static std::map<std::pair<std::string, int>, Snapshot> cache;
  auto [it, fresh] = cache.try_emplace({config, horizon});
  Snapshot& s = it->second;
  if (!fresh) return s;
  ocplab::problems::Scenario sc = ocplab::problems::load_scenario(ocplab::problems::resolve_scenario(scenario_of(config)));
  sc.controller.bounds = sc.bounds;  // the QP with the plan's hard bounds, as measured in docs/benchmarks.md
  sc.controller.N = horizon;
  if (!soft_config(config)) {
    sc.controller.soft_obstacles.reset();
    sc.controller.obstacle_backoff = 0.0;
  }
  s.ocp = std::make_unique<ocplab::core::Ocp>(ocplab::problems::build_nmpc_ocp(sc));
  Eigen::VectorXd ref = s.ocp->initial_state();
  ref[1] += 1.0;
  s.ocp->set_state_reference(ref);
  s.solver = std::make_unique<rti::RtiSqp>(*s.ocp);
  s.x = s.ocp->initial_state();
  s.u = Eigen::VectorXd::Zero(s.ocp->nu());
  s.solver->initialize_from_bounds(s.x);
  ocplab::integrators::Rk4 rk4(s.ocp->model());
  Eigen::VectorXd next(s.ocp->nx());
  for (int i = 0; i < 8; ++i) {  // into the maneuver, on the model itself
    s.solver->prepare();
    s.solver->feedback(s.x, s.u);
    rk4.step(s.x, s.u, s.ocp->parameters(), s.ocp->time_steps()[0], next);
    s.x = next;
    s.solver->shift();
  }
  s.guess = s.solver->trajectory();
  s.solver->prepare();
  s.solver->feedback(s.x, s.u);
  s.qp = s.solver->qp();
  return s;
}

enum class Phase { feedback, preparation, iteration };

void rti_phase(benchmark::State& state, std::string config, Phase phase) {
  Snapshot& s = snapshot(config, static_cast<int>(state.range(0)));
  long fast = 0, calls = 0, qp_iterations = 0, as_iterations = 0;
  double linearization = 0.0, factorization = 0.0;
  for (auto _ : state) {
    s.solver->initialize(s.guess);
    double seconds = 0.0;
    if (phase == Phase::feedback) {
      s.solver->prepare();
      const auto t0 = Clock::now();
      const rti::FeedbackInfo info = s.solver->feedback(s.x, s.u);
      seconds = std::chrono::duration<double>(Clock::now() - t0).count();
      fast += info.fast_path;
      qp_iterations += info.qp_iterations;
      if (info.status != ocplab::core::StatusCode::success) state.SkipWithError(info.message);
    } else {
      const auto t0 = Clock::now();
      const rti::PrepareInfo prep = s.solver->prepare();
      linearization += prep.linearization_s;
      factorization += prep.factorization_s;
      as_iterations += prep.active_set_iterations;
      if (phase == Phase::iteration) {
        const rti::FeedbackInfo info = s.solver->feedback(s.x, s.u);
        fast += info.fast_path;
        qp_iterations += info.qp_iterations;
      }
      seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    }
    ++calls;
    benchmark::DoNotOptimize(s.u.data());
    state.SetIterationTime(seconds);
  }
  if (phase != Phase::feedback) {
    state.counters["linearization_us"] = 1e6 * linearization / static_cast<double>(calls);
    state.counters["factorization_us"] = 1e6 * factorization / static_cast<double>(calls);
    state.counters["riccati_per_prepare"] = static_cast<double>(as_iterations) / static_cast<double>(calls);
  }
  if (phase != Phase::preparation) {
    state.counters["fast_path"] = static_cast<double>(fast) / static_cast<double>(calls);
    state.counters["qp_iterations"] = static_cast<double>(qp_iterations) / static_cast<double>(calls);
  }
}

// The interior point method in the loop: 30 RTI ticks of the waypoint step on the
// model, every sweep rejected (fast_path_kkt_tolerance tiny) so that each
// feedback is the interior point solve, started cold or from the preparation's
// solution at the predicted state (warm_start_qp).  Time per tick; counter: IPM
// iterations per tick.
void ipm_in_loop(benchmark::State& state, std::string config, bool warm) {
  const int horizon = static_cast<int>(state.range(0));
  Snapshot& s = snapshot(config, horizon);
  rti::RtiOptions options;
  options.fast_path_kkt_tolerance = 1e-300;
  options.warm_start_qp = warm;
  rti::RtiSqp solver(*s.ocp, options);
  ocplab::integrators::Rk4 rk4(s.ocp->model());
  Eigen::VectorXd next(s.ocp->nx()), u(s.ocp->nu());
  long iterations = 0, ticks = 0;
  for (auto _ : state) {
    Eigen::VectorXd x = s.ocp->initial_state();
    solver.initialize_from_bounds(x);
    double seconds = 0.0;
    for (int i = 0; i < 30; ++i) {
      solver.prepare();
      const auto t0 = Clock::now();
      const rti::FeedbackInfo info = solver.feedback(x, u);
      seconds += std::chrono::duration<double>(Clock::now() - t0).count();
      if (info.status != ocplab::core::StatusCode::success) state.SkipWithError(info.message);
      iterations += info.qp_iterations;
      ++ticks;
      rk4.step(x, u, s.ocp->parameters(), s.ocp->time_steps()[0], next);
      x = next;
      solver.shift();
    }
    state.SetIterationTime(seconds / 30.0);
  }
  state.counters["ipm_iterations_per_tick"] = static_cast<double>(iterations) / static_cast<double>(ticks);
}

template <class Solver>
void qp_solve(benchmark::State& state, std::string config) {
  Snapshot& s = snapshot(config, static_cast<int>(state.range(0)));
  Solver solver;
  solver.setup(s.qp.dims);
  qp::OcpQpSolution sol(s.qp.dims);
  int iterations = 0;
  for (auto _ : state) {
    const qp::QpStats st = solver.solve(s.qp, sol);
    if (st.status != ocplab::core::StatusCode::success) state.SkipWithError(st.message);
    iterations = st.iterations;
    benchmark::DoNotOptimize(sol.u[0].data());
  }
  state.counters["ipm_iterations"] = iterations;
}

void register_all() {
  for (const std::string config : {"formation_soft"}) {
    for (const auto& [family, phase] :
         {std::pair{"rti_feedback", Phase::feedback}, std::pair{"rti_iteration", Phase::iteration}}) {
      benchmark::RegisterBenchmark((std::string(family) + "/" + config).c_str(), rti_phase, config, phase)
          ->ArgName("N")->Arg(20)->Arg(60)->Arg(200)->UseManualTime()->Unit(benchmark::kMicrosecond);
    }
    benchmark::RegisterBenchmark(("qp_structured/" + config).c_str(), qp_solve<qp::StructuredIpm>, config)
        ->ArgName("N")->Arg(20)->Arg(60)->Arg(200)->Unit(benchmark::kMicrosecond);
  }
  for (const std::string config : {"single", "formation"}) {
    for (const bool warm : {false, true}) {
      benchmark::RegisterBenchmark(("ipm_in_loop/" + config + (warm ? "/warm" : "/cold")).c_str(), ipm_in_loop, config,
                                   warm)
          ->ArgName("N")->Arg(20)->Arg(60)->UseManualTime()->Unit(benchmark::kMicrosecond);
    }
  }
  for (const std::string config : {"single", "formation"}) {
    for (const auto& [family, phase] : {std::pair{"rti_feedback", Phase::feedback},
                                        std::pair{"rti_preparation", Phase::preparation},
                                        std::pair{"rti_iteration", Phase::iteration}}) {
      benchmark::RegisterBenchmark((std::string(family) + "/" + config).c_str(), rti_phase, config, phase)
          ->ArgName("N")->Arg(10)->Arg(20)->Arg(40)->Arg(60)->Arg(100)->Arg(200)
          ->UseManualTime()->Unit(benchmark::kMicrosecond);
    }
    benchmark::RegisterBenchmark(("qp_structured/" + config).c_str(), qp_solve<qp::StructuredIpm>, config)
        ->ArgName("N")->Arg(10)->Arg(20)->Arg(40)->Arg(60)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);
    // The condensed baseline's O(N^3): the formation's dense QP at N = 200 has
    // 2400 variables and several thousand dense rows, minutes per solve.
    auto* condensed =
        benchmark::RegisterBenchmark(("qp_condensed/" + config).c_str(), qp_solve<qp::CondensedQp>, config)
            ->ArgName("N")->Arg(10)->Arg(20)->Arg(40)->Arg(60)->Arg(100)->Unit(benchmark::kMicrosecond);
    if (config == "single") condensed->Arg(200);
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
