#pragma once
// `ocplab compare` and `ocplab compare-merge`: a campaign of cases (scenario x backend x
// transcription), every case of a scenario planned from the same initial guess (the
// scenario's, or a plan.csv), timed over repeated solves, one row per case in
// compare.csv and compare.json; shards of a campaign and their merge.
//
// A row's status is the solver's (core/status.hpp), "unsupported" when the backend
// refuses the problem before solving (supports(), soft constraints, not built; the
// reason is the row's message), or "crash" when the solving process died.  A row is
// *solved* when its status is success or acceptable and c_max <= kCompareFeasibilityTolerance;
// the gap of a row is (cost - best) / max(1, |best|), best the least cost of a solved
// row of the same scenario; whether it is at another local optimum is judged against the
// rows of the same discretization of the dynamics (compare_discretization).
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "backends/solver.hpp"
#include "core/ocp.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {

/// Largest c_max of a solved row: ALTRO's default constraint_tolerance and the thesis's
/// C_max target (the other backends' defaults are tighter).
inline constexpr double kCompareFeasibilityTolerance = 1e-5;
/// Largest gap of a solved row that counts as the best optimum (larger: another local optimum).
inline constexpr double kCompareSameOptimumGap = 1e-4;

struct CompareOptions {
  std::vector<std::string> scenarios;  // files or shipped names, as given
  std::vector<std::string> backends = {"ipopt", "altro", "nlopt-slsqp", "rti"};
  /// Canonical names, applied to the backends that transcribe (ipopt, nlopt-slsqp);
  /// empty: each one's default transcription.
  std::vector<std::string> transcriptions;
  /// Options per backend id (--option id.key=value), after the scenario's planner.options
  /// when the scenario's planner.backend is that id.
  std::map<std::string, backends::OptionMap> options;
  int repeat = 1;     // solves per case; times are their median, min and max
  std::string guess;  // a plan.csv for every scenario ("" = each scenario's initial guess)
  int shard = 1, shards = 1;
};

/// "ipopt,altro" -> ids; ValidationError("--backends", ...) naming an unknown or repeated one.
std::vector<std::string> parse_backend_list(const std::string& text);
/// "ms,collocation" -> canonical names; ValidationError("--transcriptions", ...) likewise.
std::vector<std::string> parse_transcription_list(const std::string& text);
/// "id.key=value" items -> options per backend id; ValidationError("--option", ...) for a
/// malformed item or a backend that is not among `backends`.  Keys and values are
/// checked by the backends (CompareCampaign).
std::map<std::string, backends::OptionMap> parse_backend_options(const std::vector<std::string>& items,
                                                                 const std::vector<std::string>& backends);

/// A plan.csv as the guess of an OCP: the columns must be the model's states and inputs
/// (read_plan_csv) and the rows its knots at its times.  Throws ValidationError naming
/// the file and line or column.
core::Trajectory read_guess_csv(const std::string& path, const core::Ocp& ocp, const core::Trajectory& grid);

struct CompareCase {
  int index = 0;
  int scenario = 0;           // into CompareCampaign::scenarios()
  std::string backend;
  std::string transcription;  // canonical, "" for a backend that does not transcribe
  std::string solver;         // "ipopt/collocation", "altro"
};

/// A campaign with everything loaded and checked up front: scenarios, their OCPs and
/// guesses, every backend's options (a bad key or value is a ValidationError naming
/// "--option <id>.<key>").  Cases are scenario-major, then backend, then transcription.
class CompareCampaign {
 public:
  explicit CompareCampaign(CompareOptions options);

  [[nodiscard]] const CompareOptions& options() const { return options_; }
  [[nodiscard]] const std::vector<problems::Scenario>& scenarios() const { return scenarios_; }
  [[nodiscard]] const std::vector<CompareCase>& cases() const { return cases_; }
  /// The cases of this shard (index % shards == shard - 1).
  [[nodiscard]] std::vector<int> shard_cases() const;
  /// What makes two shards parts of one campaign (compare.json "campaign").
  [[nodiscard]] const nlohmann::json& identity() const { return identity_; }

  /// Solves case `index` options().repeat times from its scenario's guess: the row
  /// (without gap and optimum, see rank_compare_rows) and, when the solve returned a
  /// full trajectory, that trajectory in *plan (left empty otherwise).
  [[nodiscard]] nlohmann::json solve(int index, core::Trajectory* plan) const;

 private:
  CompareOptions options_;
  std::vector<problems::Scenario> scenarios_;
  std::vector<core::Ocp> ocps_;
  std::vector<core::Trajectory> guesses_;
  std::vector<CompareCase> cases_;
  nlohmann::json identity_;
};

/// The row of a case that did not produce a result (status "crash", the reason as message).
nlohmann::json crashed_compare_row(const CompareCase& c, const std::string& scenario, const std::string& reason);

/// The NLP a transcription makes of the dynamics: "collocation" (Hermite-Simpson) or "rk4"
/// (multiple and single shooting, and the stage-wise backends: RK4 over the same grid, so
/// one NLP whose optima they share).
std::string compare_discretization(const std::string& transcription);

/// Sets every row's "solved", "discretization", "gap" (to the best solved cost of its
/// scenario) and "optimum": for a solved row "best" within kCompareSameOptimumGap of the best
/// solved cost of the same scenario and discretization, "other" above it (another local
/// optimum of the same NLP), "" otherwise.
void rank_compare_rows(std::vector<nlohmann::json>& rows);

/// Per scenario: rows, solved and unsupported ones, best cost and solver (overall and per
/// discretization), the solvers at another local optimum.
nlohmann::json compare_scenario_summary(const std::vector<nlohmann::json>& rows);

/// compare.csv: one line per row (every field but the iteration log).
std::string compare_csv(const std::vector<nlohmann::json>& rows);

/// compare.json: the campaign's identity, the shard, the tolerances, the rows (with
/// their iteration logs) and the per-scenario summary.
nlohmann::json compare_document(const nlohmann::json& identity, const std::string& shard,
                                const std::vector<nlohmann::json>& rows);

/// Joins shard directories of one campaign (each with compare.json; plans/ copied by
/// the caller): every case exactly once, or a ValidationError naming the missing or
/// repeated case or the differing part of the identity.  Returns the merged compare.json.
nlohmann::json merge_compares(const std::vector<std::string>& dirs);

}  // namespace ocplab::control
