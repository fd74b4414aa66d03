// `ocplab qp`: replays a stage-wise QP dumped by the controller (qp_json.hpp).
#include <chrono>
#include <iostream>
#include <memory>
#include <string>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "apps/qp_output.hpp"
#include "control/run_files.hpp"
#include "backends/qp/condensed_qp.hpp"
#include "backends/qp/qp_json.hpp"
#include "backends/qp/structured_ipm.hpp"
#include "core/validation.hpp"

namespace ocplab::apps {
namespace {

/// Condensing eliminates the states with the dynamics: it needs one nx for every
/// stage and one nu for stages 0..N-1.  Names the first offending stage in the
/// file's own terms.
void require_uniform_dims(const qp::OcpQpDims& dims, const std::string& path) {
  const int n = dims.horizon();
  const auto at = [](int k) { return static_cast<std::size_t>(k); };
  for (int k = 1; k <= n; ++k) {
    if (dims.nx[at(k)] != dims.nx[0])
      throw core::ValidationError(path + ": stages[" + std::to_string(k) + "].nx",
                                  "the condensed solver needs the same nx at every stage (stage 0 has " +
                                      std::to_string(dims.nx[0]) + ", stage " + std::to_string(k) + " has " +
                                      std::to_string(dims.nx[at(k)]) + "); use --solver structured");
  }
  for (int k = 1; k < n; ++k) {
    if (dims.nu[at(k)] != dims.nu[0])
      throw core::ValidationError(path + ": stages[" + std::to_string(k) + "].nu",
                                  "the condensed solver needs the same nu at stages 0..N-1 (stage 0 has " +
                                      std::to_string(dims.nu[0]) + ", stage " + std::to_string(k) + " has " +
                                      std::to_string(dims.nu[at(k)]) + "); use --solver structured");
  }
}

}  // namespace

QpReplay replay_qp(const qp::OcpQp& problem, const std::string& solver_name, const std::string& name,
                   const std::string& solver_field) {
  std::unique_ptr<qp::QpSolver> solver;
  if (solver_name == "structured") {
    solver = std::make_unique<qp::StructuredIpm>();
  } else if (solver_name == "condensed") {
    solver = std::make_unique<qp::CondensedQp>();
  } else {
    throw core::ValidationError(solver_field, "unknown solver '" + solver_name + "' (expected structured or condensed)");
  }
  if (solver_name == "condensed") require_uniform_dims(problem.dims, name);
  QpReplay replay;
  replay.solver = solver->name();
  solver->setup(problem.dims);
  replay.solution.resize(problem.dims);
  const auto t0 = std::chrono::steady_clock::now();
  replay.stats = solver->solve(problem, replay.solution);
  replay.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return replay;
}

int run_qp(const QpArgs& args) {
  return run_guarded([&] {
    const std::string& file = args.file;
    if (args.solver != "structured" && args.solver != "condensed") {
      throw core::ValidationError("--solver", "unknown solver '" + args.solver + "' (expected structured or condensed)");
    }
    // read_qp_json names the path (unreadable file, JSON syntax) or the field.
    const qp::OcpQp problem = [&] {
      try {
        return qp::read_qp_json(file);
      } catch (const core::ValidationError& e) {
        if (e.field() == file) throw;
        throw core::ValidationError(file + ": " + e.field(), std::string(e.what()).substr(e.field().size() + 2));
      }
    }();
    const QpReplay replay = replay_qp(problem, args.solver, file, "--solver");

    // The result first, so a failure to write --out still shows it.
    std::cout << (args.json ? qp_replay_json(replay).dump(2) : qp_replay_text(replay)) << "\n" << std::flush;
    if (!args.out.empty()) control::write_file_atomically(args.out, qp_solution_json(replay).dump(2) + "\n");
    const bool ok =
        replay.stats.status == core::StatusCode::success || replay.stats.status == core::StatusCode::acceptable;
    return ok ? 0 : 1;
  });
}

void register_qp_command(CLI::App& app) {
  add_command(app, "qp", "Replay a stage-wise QP dumped by the controller (JSON) with a QP solver", run_qp,
              [](CLI::App& cmd, QpArgs& args) {
                cmd.add_option("file", args.file, "QP file (format ocplab-ocp-qp, see backends/qp/qp_json.hpp)")
                    ->required()
                    ->type_name("FILE");
                cmd.add_option("--solver", args.solver, "structured | condensed (default: structured)");
                cmd.add_flag("--json", args.json, "Print JSON instead of one line of text");
                cmd.add_option("--out", args.out,
                               "Write the full solution (x, u, pi and multipliers per stage) as JSON to FILE")
                    ->type_name("FILE");
              });
}

}  // namespace ocplab::apps
