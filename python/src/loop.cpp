// ocplab.run (the closed loop, steps as arrays), ocplab.sweep, ocplab.montecarlo, ocplab.tune.
#include <cmath>
#include <cstdio>
#include <fstream>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "bindings.hpp"
#include "control/montecarlo.hpp"
#include "control/run_output.hpp"
#include "control/tune.hpp"
#include "problems/scenario.hpp"

namespace ocplab::python {
namespace {

/// What ocplab.run returns.
struct RunResult {
  std::string scenario, status, message, dir;
  bool ok = false;
  py::object summary;  // summary.json as a dict
  py::object steps;    // column name -> array (numbers; float64, NaN where missing) or list of str
  py::object plans;    // the plans used: list of dicts
  std::vector<std::string> columns;
};

/// steps_table's columns as numpy arrays that own their buffers (moved, not copied).
py::dict steps_dict(control::StepTable&& table, std::vector<std::string>* names) {
  py::dict out;
  for (control::StepTable::Column& c : table.columns) {
    names->push_back(c.name);
    if (c.kind == control::StepTable::Kind::text) {
      out[py::str(c.name)] = py::cast(c.texts);
    } else {
      out[py::str(c.name)] = take_vector(std::move(c.values));
    }
  }
  return out;
}

std::string out_dir(const py::object& out, const std::string& fallback) {
  return out.is_none() ? fallback : py::str(out).cast<std::string>();
}

RunResult run(const py::object& scenario_arg, const py::object& out, const py::object& plan, const std::string& plan_cache,
              bool no_cache, const std::string& dump_qp, const py::object& progress_arg) {
  const problems::Scenario scenario = scenario_of(scenario_arg);
  const Progress progress(progress_arg);
  apps::RunArgs args;
  args.plan_cache = plan_cache;
  args.no_cache = no_cache;
  args.dump_qp = dump_qp;
  if (!plan.is_none()) args.plan = py::str(plan).cast<std::string>();
  const std::string dir = out_dir(out, "");
  RunResult r;
  control::StepTable table;
  without_gil([&] {
    control::ExperimentOptions options;
    double next_line_t = 0.0;  // printed: a line per simulated second; a callback: every tick
    if (progress.active()) {
      options.progress = [&](double t, double t_end, const control::LoopRecord& last) {
        if (progress.print) {
          if (t + 1e-9 < next_line_t) return;
          next_line_t = std::floor(t + 1e-9) + 1.0;
        }
        char line[160];
        std::snprintf(line, sizeof line, "  t %7.2f / %.2f s  e_p %.4f m  e_att %.4f  fd %6.1f us", t, t_end, last.e_p,
                      last.e_att, 1e6 * last.step.feedback_s);
        progress({{"t", t}, {"t_end", t_end}, {"e_p", last.e_p}, {"e_att", last.e_att},
                  {"feedback_s", last.step.feedback_s}},
                 line);
      };
    }
    const auto say = [&](const std::string& line) {
      if (progress.active()) progress({{"plan", line}}, line);
    };
    apps::Flight flight = apps::fly(scenario, args, dir, say, options);
    table = control::steps_table(scenario, flight.result);
    r.status = std::string(core::to_string(flight.result.status.code));
    r.message = flight.result.status.message;
    r.ok = flight.result.status.ok();
    py::gil_scoped_acquire gil;
    r.summary = to_python(flight.summary);
    r.plans = to_python(flight.plans);
  });
  r.scenario = scenario.name;
  r.dir = dir;
  r.steps = steps_dict(std::move(table), &r.columns);
  return r;
}

py::object sweep(const py::object& scenario_arg, const py::object& sets, int jobs, const py::object& out,
                 const std::string& shard, const std::string& plan_cache, bool progress) {
  const problems::Scenario base = scenario_of(scenario_arg);
  apps::SweepArgs args;
  // {key: [values]} or ["key=v1,v2", ...] (the CLI's --set).
  if (py::isinstance<py::dict>(sets)) {
    for (const auto& [k, v] : sets.cast<py::dict>()) {
      const std::string key = py::str(k).cast<std::string>();
      std::string item = key + "=";
      py::list values;
      if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
        for (const py::handle& e : v) values.append(e);
      } else {
        values.append(v);
      }
      for (std::size_t i = 0; i < values.size(); ++i) {
        item += (i ? "," : "") + to_json(values[i], key).dump();
      }
      args.sets.push_back(item);
    }
  } else {
    args.sets = sets.cast<std::vector<std::string>>();
  }
  args.jobs = jobs;
  args.shard = shard;
  args.plan_cache = plan_cache;
  args.out = out_dir(out, "");
  apps::SweepOutcome outcome = without_gil([&] { return apps::sweep(base, args, !progress); });
  py::dict d = to_python(outcome.info);
  d["dir"] = outcome.dir;
  d["failed"] = outcome.failed;
  py::list rows;
  for (const nlohmann::json& row : outcome.rows) rows.append(to_python(row));
  d["rows"] = rows;
  return d;
}

py::object montecarlo(const py::object& scenario_arg, int runs, unsigned long long seed, int jobs, double deadline_s,
                      double fault_probability, const std::string& shard, const py::object& out,
                      const std::string& plan_cache, const py::object& progress_arg) {
  const problems::Scenario scenario = scenario_of(scenario_arg);
  const Progress progress(progress_arg);
  apps::MonteCarloArgs args;
  args.runs = runs;
  args.seed = seed;
  args.jobs = jobs;
  args.deadline_s = deadline_s;
  args.fault_probability = fault_probability;
  args.shard = shard;
  control::MonteCarloOptions options = apps::campaign_options(scenario, args);
  const std::string dir = out_dir(out, "");
  std::vector<control::MonteCarloRun> done;
  const nlohmann::json summary = without_gil([&] {
    control::PlanCacheOptions cache;
    cache.directory = plan_cache;
    const control::PlanProvider planner = [&](const problems::Scenario& s) { return control::cached_plan(s, cache); };
    if (progress.active()) {
      options.progress = [&](int n, int total) {
        progress({{"done", n}, {"total", total}}, "  " + std::to_string(n) + " / " + std::to_string(total) + " runs");
      };
    }
    nlohmann::json j = control::run_monte_carlo(scenario, planner, options, &done);
    if (!dir.empty()) control::write_monte_carlo_directory(dir, j, done);
    return j;
  });
  py::dict d = to_python(summary);
  py::list rows;
  for (const control::MonteCarloRun& r : done) rows.append(to_python(control::monte_carlo_run_json(r)));
  d["run_figures"] = rows;
  d["dir"] = dir;
  return d;
}

py::object tune(const py::object& scenario_arg, const std::vector<std::string>& params, const std::string& algorithm,
                const std::string& metric, int max_evals, double lower, double upper, const py::object& out,
                const std::string& plan_cache, const py::object& progress_arg) {
  const problems::Scenario base = scenario_of(scenario_arg);
  const Progress progress(progress_arg);
  apps::TuneArgs args;
  args.params = params;
  args.algorithm = algorithm;
  args.metric = metric;
  args.max_evals = max_evals;
  args.lower = lower;
  args.upper = upper;
  const control::TuneProblem problem = apps::tune_problem(base, args);
  const std::string dir = out_dir(out, "");
  control::TuneResult res = without_gil([&] {
    if (!dir.empty()) control::make_directory(dir);
    control::TuneResult t = control::tune_weights(problem, apps::memoized_plans(plan_cache),
                                                  [&](const control::TuneEvaluation& e) {
                                                    if (!progress.active()) return;
                                                    char line[96];
                                                    std::snprintf(line, sizeof line, "  %3d  J %.6g", e.index, e.metric);
                                                    progress({{"index", e.index}, {"metric", e.metric}}, line);
                                                  });
    if (!dir.empty()) apps::write_tune_directory(dir, t);
    return t;
  });
  py::dict d = to_python(res.summary);
  d["tuned"] = py::cast(std::move(res.tuned));
  d["dir"] = dir;
  return d;
}

/// A list of names or a comma-separated string -> "a,b" (the CLI's form).
std::string joined(const py::object& items) {
  if (py::isinstance<py::str>(items)) return items.cast<std::string>();
  std::string out;
  for (const py::handle& h : items) out += (out.empty() ? "" : ",") + py::str(h).cast<std::string>();
  return out;
}

py::object compare(const py::object& scenarios, const py::object& backends, const py::object& transcriptions,
                   int repeat, int jobs, const py::object& options, const py::object& guess, const std::string& shard,
                   const py::object& out, bool progress) {
  apps::CompareArgs args;
  const py::list list = py::isinstance<py::str>(scenarios) ? py::list(py::make_tuple(scenarios)) : py::list(scenarios);
  for (const py::handle& h : list) args.scenarios.push_back(py::str(h).cast<std::string>());
  args.backends = joined(backends);
  args.transcriptions = transcriptions.is_none() ? "" : joined(transcriptions);
  args.repeat = repeat;
  args.jobs = jobs;
  // {"ipopt.max_iter": 50} or ["ipopt.max_iter=50"] (the CLI's --option).
  if (py::isinstance<py::dict>(options)) {
    for (const auto& [k, v] : options.cast<py::dict>()) {
      const std::string key = py::str(k).cast<std::string>();
      const nlohmann::json value = to_json(v, key);
      args.options.push_back(key + "=" + (value.is_string() ? value.get<std::string>() : value.dump()));
    }
  } else if (!options.is_none()) {
    args.options = options.cast<std::vector<std::string>>();
  }
  if (!guess.is_none()) args.guess = py::str(guess).cast<std::string>();
  args.shard = shard;
  args.out = out_dir(out, "");
  const apps::CompareOutcome outcome = without_gil([&] { return apps::compare(args, !progress); });
  std::ifstream in(outcome.dir + "/compare.json");
  const nlohmann::json document = nlohmann::json::parse(in);
  py::dict d = to_python(document);
  d["dir"] = outcome.dir;
  d["crashes"] = outcome.crashes;
  return d;
}

}  // namespace

void bind_loop(py::module_& m) {
  py::class_<RunResult>(m, "RunResult", "A closed-loop run: summary.json as a dict and steps.csv's columns as arrays")
      .def_readonly("scenario", &RunResult::scenario)
      .def_readonly("ok", &RunResult::ok)
      .def_readonly("status", &RunResult::status)
      .def_readonly("message", &RunResult::message)
      .def_readonly("summary", &RunResult::summary)
      .def_readonly("steps", &RunResult::steps,
                    "dict: steps.csv's column name -> float64 array (NaN where a record has no such cell) or list "
                    "of str (controller, status, source)")
      .def_readonly("columns", &RunResult::columns, "the step columns in steps.csv's order")
      .def_readonly("plans", &RunResult::plans)
      .def_readonly("dir", &RunResult::dir)
      .def("__repr__", [](const RunResult& r) {
        return "<ocplab.RunResult " + r.scenario + ": " + r.status + ", " +
               std::to_string(py::len(r.steps.attr("get")("t", py::list()))) + " steps>";
      });
  const apps::RunArgs run_defaults;
  m.def("run", &run, py::arg("scenario"), py::kw_only(), py::arg("out") = py::none(), py::arg("plan") = py::none(),
        py::arg("plan_cache") = run_defaults.plan_cache, py::arg("no_cache") = false, py::arg("dump_qp") = "",
        py::arg("progress") = false,
        "Flies the closed loop (as `ocplab run`): plans through the cache (or tracks plan=plan.csv); out=DIR also "
        "writes the run directory; dump_qp='0,17' or 'fallback' writes those steps' QPs there (ocplab.QP.load). "
        "The GIL is released; Ctrl-C interrupts.");
  const apps::SweepArgs sweep_defaults;
  m.def("sweep", &sweep, py::arg("scenario"), py::arg("sets"), py::kw_only(), py::arg("jobs") = sweep_defaults.jobs,
        py::arg("out") = py::none(), py::arg("shard") = sweep_defaults.shard,
        py::arg("plan_cache") = sweep_defaults.plan_cache, py::arg("progress") = false,
        "Closed-loop runs over the grid of {key: [values]} (as `ocplab sweep`; out defaults to "
        "results/sweep_<name>): sweep.json's keys plus rows (one dict per point) and failed");
  const apps::MonteCarloArgs mc;
  m.def("montecarlo", &montecarlo, py::arg("scenario"), py::kw_only(), py::arg("runs") = mc.runs,
        py::arg("seed") = mc.seed, py::arg("jobs") = mc.jobs, py::arg("deadline_s") = mc.deadline_s,
        py::arg("fault_probability") = mc.fault_probability, py::arg("shard") = mc.shard, py::arg("out") = py::none(),
        py::arg("plan_cache") = mc.plan_cache, py::arg("progress") = false,
        "Seeded perturbed runs (as `ocplab montecarlo`): the summary dict plus run_figures (one dict per run); "
        "out=DIR writes the campaign directory");
  const apps::CompareArgs cmp;
  m.def("compare", &compare, py::arg("scenarios"), py::kw_only(), py::arg("backends") = cmp.backends,
        py::arg("transcriptions") = py::none(), py::arg("repeat") = cmp.repeat, py::arg("jobs") = cmp.jobs,
        py::arg("options") = py::none(), py::arg("guess") = py::none(), py::arg("shard") = cmp.shard,
        py::arg("out") = py::none(), py::arg("progress") = false,
        "Every (scenario, backend, transcription) from the same guess (as `ocplab compare`; out defaults to "
        "results/compare): compare.json as a dict (rows, per-scenario summary) plus dir and crashes");
  const apps::TuneArgs tu;
  m.def("tune", &tune, py::arg("scenario"), py::arg("params"), py::kw_only(), py::arg("algorithm") = tu.algorithm,
        py::arg("metric") = tu.metric, py::arg("max_evals") = tu.max_evals, py::arg("lower") = tu.lower,
        py::arg("upper") = tu.upper, py::arg("out") = py::none(), py::arg("plan_cache") = tu.plan_cache,
        py::arg("progress") = false,
        "NMPC weights tuned in closed loop (as `ocplab tune`): tune.json as a dict plus the tuned Scenario");
}

}  // namespace ocplab::python
