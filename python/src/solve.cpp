// ocplab.model, ocplab.backends, ocplab.plan and its PlanResult.
#include <cstdio>

#include "apps/model_report.hpp"
#include "backends/altro/altro_solver.hpp"
#include "backends/ipopt/ipopt_ocp_solver.hpp"
#include "backends/nlopt/slsqp.hpp"
#include "backends/rti/rti_sqp.hpp"
#include "backends/solver.hpp"
#include "bindings.hpp"
#include "control/compare.hpp"
#include "control/plan_cache.hpp"
#include "control/plan_output.hpp"
#include "control/run_files.hpp"
#include "problems/scenario.hpp"

namespace ocplab::python {
namespace {

/// What ocplab.plan returns; the arrays own the solver's buffers (no copy).
struct PlanResult {
  std::string scenario, status, message, backend, transcription;
  bool ok = false;
  int iterations = 0;
  double cost = 0, c_max = 0, kkt = 0, solve_time_s = 0;
  py::object t, states, inputs;  // (K,), (K, nx), (K - 1, nu)
  std::vector<std::string> state_names, input_names;
  py::object summary;  // plan.json as a dict
  std::string dir;     // where it was written ("" if not)
};

std::vector<std::string> option_keys(const std::string& id) {
  if (id == "rti") return backends::rti::rti_option_table().keys();
  if (id == "altro") return backends::altro::altro_option_table().keys();
  if (id == "ipopt") return backends::ipopt_option_table().keys();
  if (id == "nlopt-slsqp") return backends::nlopt::slsqp_option_table().keys();
  return {};
}

PlanResult plan(const py::object& scenario_arg, const std::string& backend, const std::string& transcription,
                const py::object& guess_arg, const py::object& out, const py::object& progress_arg) {
  const problems::Scenario scenario = scenario_of(scenario_arg);
  const Progress progress(progress_arg);
  const std::string dir = out.is_none() ? "" : py::str(out).cast<std::string>();
  const std::string id = backend.empty() ? scenario.planner.backend : backend;
  backends::OcpResult result;
  const core::Ocp ocp = problems::build_planning_ocp(scenario);
  core::Trajectory guess = problems::initial_guess(scenario, ocp);
  // A plan.csv as the guess, checked against the model and the knots (like `plan --guess`).
  if (!guess_arg.is_none()) guess = control::read_guess_csv(py::str(guess_arg).cast<std::string>(), ocp, guess);
  nlohmann::json summary;
  without_gil([&] {
    backends::SolverConfig config = control::planner_config(scenario, id, transcription);
    if (progress.active()) {
      config.progress = [&progress](const backends::IterationRecord& r) {
        char line[160];
        std::snprintf(line, sizeof line, "  iteration %4d  objective %.6e  primal inf %.2e  dual inf %.2e  %7.1f s",
                      r.iteration, r.objective, r.primal_infeasibility, r.dual_infeasibility, r.time_s);
        progress({{"iteration", r.iteration},
                  {"objective", r.objective},
                  {"primal_infeasibility", r.primal_infeasibility},
                  {"dual_infeasibility", r.dual_infeasibility},
                  {"time_s", r.time_s}},
                 line);
      };
    }
    auto solver = backends::make_solver(id, config);  // a bad id or option: ValidationError
    if (!dir.empty()) control::make_directory(dir);
    result = solver->solve(ocp, guess);
    summary = control::plan_json(scenario, ocp, result);
    if (!dir.empty()) control::write_plan_directory(dir, scenario, ocp, result);
  });
  PlanResult p;
  p.scenario = scenario.name;
  p.status = std::string(core::to_string(result.summary.status.code));
  p.message = result.summary.status.message;
  p.ok = result.summary.status.ok();
  p.backend = result.summary.backend;
  p.transcription = result.transcription;
  p.iterations = result.summary.iterations;
  p.cost = result.summary.cost;
  p.c_max = result.summary.c_max;
  p.kkt = result.summary.kkt;
  p.solve_time_s = result.summary.solve_time_s;
  p.state_names = ocp.model().state_names();
  p.input_names = ocp.model().input_names();
  p.t = take_vector(std::move(result.trajectory.t));
  p.states = take_transposed(std::move(result.trajectory.x));
  p.inputs = take_transposed(std::move(result.trajectory.u));
  p.summary = to_python(summary);
  p.dir = dir;
  return p;
}

}  // namespace

void bind_solve(py::module_& m) {
  m.def(
      "model",
      [](const std::string& name) {
        return to_python(apps::describe_model(name).json);
      },
      py::arg("name"),
      "A configuration (single, payload, formation, pair) or a scenario's model: the keys of `ocplab model --json`");
  m.def(
      "backends",
      [] {
        py::list out;
        for (const std::string& id : backends::solver_ids()) {
          py::dict d;
          d["id"] = id;
          d["available"] = backends::make_solver(id)->available();
          d["options"] = option_keys(id);
          out.append(d);
        }
        return out;
      },
      "The registered planning backends: id, available, option keys (docs/options.md)");

  py::class_<PlanResult>(m, "PlanResult", "An offline plan: what `ocplab plan` writes, with the trajectory as arrays")
      .def_readonly("scenario", &PlanResult::scenario)
      .def_readonly("ok", &PlanResult::ok, "success or acceptable")
      .def_readonly("status", &PlanResult::status)
      .def_readonly("message", &PlanResult::message)
      .def_readonly("backend", &PlanResult::backend)
      .def_readonly("transcription", &PlanResult::transcription)
      .def_readonly("iterations", &PlanResult::iterations)
      .def_readonly("cost", &PlanResult::cost)
      .def_readonly("c_max", &PlanResult::c_max)
      .def_readonly("kkt", &PlanResult::kkt)
      .def_readonly("solve_time_s", &PlanResult::solve_time_s)
      .def_readonly("t", &PlanResult::t, "knot times, shape (K,)")
      .def_readonly("states", &PlanResult::states, "shape (K, nx): one knot per row, columns state_names")
      .def_readonly("inputs", &PlanResult::inputs, "shape (K - 1, nu): input held over [t_k, t_k+1)")
      .def_readonly("state_names", &PlanResult::state_names)
      .def_readonly("input_names", &PlanResult::input_names)
      .def_readonly("summary", &PlanResult::summary, "plan.json as a dict (iterations_log included)")
      .def_readonly("dir", &PlanResult::dir, "the directory written ('' when out was None)")
      .def("__repr__", [](const PlanResult& p) {
        char buf[256];
        const std::string solver = p.transcription.empty() ? p.backend : p.backend + "/" + p.transcription;
        std::snprintf(buf, sizeof buf, "<ocplab.PlanResult %s %s: %s, %d iterations, cost %.6g, c_max %.2e>",
                      p.scenario.c_str(), solver.c_str(), p.status.c_str(), p.iterations, p.cost, p.c_max);
        return std::string(buf);
      });
  m.def("plan", &plan, py::arg("scenario"), py::kw_only(), py::arg("backend") = "", py::arg("transcription") = "",
        py::arg("guess") = py::none(), py::arg("out") = py::none(), py::arg("progress") = false,
        "Plans a scenario offline (as `ocplab plan`): backend and transcription default to the scenario's; "
        "guess=plan.csv starts from that plan; out=DIR also writes plan.csv and plan.json there. The GIL is "
        "released; Ctrl-C interrupts.");
}

}  // namespace ocplab::python
