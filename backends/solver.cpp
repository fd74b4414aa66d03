#include "backends/solver.hpp"

#include <chrono>
#include <cmath>
#include <exception>

#include "backends/altro/altro_ocp_solver.hpp"
#include "backends/ipopt/ipopt_ocp_solver.hpp"
#include "backends/nlopt/slsqp_ocp_solver.hpp"
#include "backends/rti/rti_ocp_solver.hpp"
#include "core/time_scaling.hpp"
#include "core/validation.hpp"

namespace ocplab::backends {

Support OcpSolver::supports(const core::Ocp& ocp) const {
  // A free initial state component (the duration of a free-time problem) is a variable
  // of the transcriptions that carry x_0: multiple shooting and collocation (altro, which
  // optimizes it in its backward pass, overrides this).
  const std::string t = transcription();
  if (ocp.has_free_initial_state() && t != "multiple_shooting" && t != "collocation") {
    return {false, "a free initial state component (horizon.free_time) needs x_0 among the NLP's variables: "
                   "multiple_shooting or collocation with ipopt or nlopt-slsqp, or altro" +
                       (t.empty() ? std::string() : " (this is " + t + ")")};
  }
  return {};
}

OcpResult OcpSolver::solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* warm) {
  const auto start = std::chrono::steady_clock::now();
  OcpResult result;
  result.summary.backend = id();
  auto fail = [&](core::StatusCode code, const std::string& message) {
    result.summary.status.code = code;
    result.summary.status.message = message;
  };
  try {
    ocp.validate();
    const Support s = supports(ocp);
    if (!available()) {
      fail(core::StatusCode::invalid_input, "backend " + id() + " is not available in this build");
    } else if (!s.ok) {
      fail(core::StatusCode::invalid_input, "backend " + id() + " does not support this problem: " + s.explanation);
    } else if (ocp.has_soft_constraints() && !handles_soft_constraints()) {
      fail(core::StatusCode::invalid_input, "backend " + id() +
                                                " does not support this problem: soft constraints are priced by rti, ipopt, "
                                                "altro and nlopt-slsqp only (make them hard for this backend)");
    } else {
      result = do_solve(ocp, guess, warm);
      core::to_physical_time(ocp, result.trajectory);  // a free-time plan's knots at k T / N
    }
  } catch (const core::ValidationError& e) {
    fail(core::StatusCode::invalid_input, e.what());
  } catch (const std::exception& e) {
    fail(core::StatusCode::internal_error, e.what());
  }
  result.summary.backend = id();
  result.summary.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::vector<std::string> solver_ids() { return {"ipopt", "rti", "altro", "nlopt-slsqp"}; }

std::unique_ptr<OcpSolver> make_solver(const std::string& id, const SolverConfig& config) {
  if (id == "ipopt") return std::make_unique<IpoptOcpSolver>(config);
  if (id == "rti") return std::make_unique<RtiOcpSolver>(config);
  if (id == "altro") return std::make_unique<AltroOcpSolver>(config);
  if (id == "nlopt-slsqp") return std::make_unique<SlsqpOcpSolver>(config);
  std::string known;
  for (const std::string& s : solver_ids()) known += (known.empty() ? "" : ", ") + s;
  throw core::ValidationError("backend", "unknown backend '" + id + "' (available: " + known + ")");
}

}  // namespace ocplab::backends
