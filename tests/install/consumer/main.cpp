// Plans a shipped scenario, shortened, with ALTRO through the installed headers and
// libraries; prints one line and exits 0 when the plan succeeded and meets its goal.
#include <cstdio>
#include <exception>

#include "backends/solver.hpp"
#include "control/sweep.hpp"
#include "problems/data_directory.hpp"
#include "problems/scenario.hpp"

int main() {
  using namespace ocplab;
  try {
    const problems::Scenario base = problems::load_scenario(problems::resolve_scenario("step"));
    const problems::Scenario s = control::apply_overrides(base, {{"horizon.knots", "51"}, {"horizon.dt", "1.0"}});
    const core::Ocp ocp = problems::build_planning_ocp(s);
    backends::SolverConfig config;
    const backends::OcpResult r = backends::make_solver("altro", config)->solve(ocp, problems::initial_guess(s, ocp));
    std::printf("consumer: data %s, scenario %s, %d knots: %s, cost %.6g, c_max %.2e\n",
                problems::data_directory().c_str(), s.file.c_str(), ocp.horizon() + 1,
                std::string(core::to_string(r.summary.status.code)).c_str(), r.summary.cost, r.summary.c_max);
    return r.summary.status.ok() && r.summary.c_max <= 1e-5 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
