#include "control/compare.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>

#include "control/csv.hpp"
#include "control/plan_cache.hpp"
#include "control/plan_output.hpp"
#include "control/shard.hpp"
#include "core/option_table.hpp"
#include "core/transcription_kind.hpp"
#include "core/validation.hpp"

namespace ocplab::control {
namespace {

/// Splits "a,b,c" at the commas; an empty item is an error naming `field`.
std::vector<std::string> split_list(const std::string& field, const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == ',') {
      if (cur.empty()) throw core::ValidationError(field, "empty item in '" + text + "'");
      out.push_back(cur);
      cur.clear();
    } else {
      cur += text[i];
    }
  }
  return out;
}

void reject_repeats(const std::string& field, const std::vector<std::string>& items) {
  std::set<std::string> seen;
  for (const std::string& s : items) {
    if (!seen.insert(s).second) throw core::ValidationError(field, "'" + s + "' given twice");
  }
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

/// The solver configuration of a backend on a scenario: the scenario's planner.options
/// when it plans with that backend, then the campaign's --option values.
backends::SolverConfig solver_config(const CompareOptions& o, const problems::Scenario& s, const std::string& backend,
                                     const std::string& transcription) {
  backends::SolverConfig config;
  config.transcription = transcription;
  if (backend == s.planner.backend) config.options = s.planner.options;
  if (const auto it = o.options.find(backend); it != o.options.end()) {
    config.options.insert(config.options.end(), it->second.begin(), it->second.end());
  }
  config.option_prefix = "--option " + backend;
  return config;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// The fields every row starts with.
nlohmann::json row_head(const CompareCase& c, const std::string& scenario) {
  return {{"index", c.index},         {"scenario", scenario}, {"solver", c.solver},
          {"backend", c.backend},     {"transcription", c.transcription}};
}

double number_or_nan(const nlohmann::json& v) {
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

bool row_solved(const nlohmann::json& r) {
  const std::string status = r.value("status", "");
  const double c_max = number_or_nan(r.value("c_max", nlohmann::json()));
  return (status == "success" || status == "acceptable") && c_max <= kCompareFeasibilityTolerance;
}

/// The compare.csv columns, in order (every row field but the iteration log).
const std::vector<std::string> kColumns = {
    "index",         "scenario",      "solver",        "backend",    "transcription", "status",
    "solved",        "discretization", "optimum",     "cost",       "gap",           "c_max",   "kkt",
    "iterations",    "time_median_s", "time_min_s",    "time_max_s", "repeat",        "clearance_m",
    "knots",         "plan",          "message"};

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::ValidationError(path, "cannot read it (not a compare directory?)");
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw core::ValidationError(path, std::string("not JSON: ") + e.what());
  }
}

}  // namespace

std::vector<std::string> parse_backend_list(const std::string& text) {
  std::vector<std::string> ids = split_list("--backends", text);
  const std::vector<std::string> known = backends::solver_ids();
  for (const std::string& id : ids) {
    if (std::find(known.begin(), known.end(), id) == known.end()) {
      throw core::ValidationError("--backends", "unknown backend '" + id + "' (available: " + join(known) + ")");
    }
  }
  reject_repeats("--backends", ids);
  return ids;
}

std::vector<std::string> parse_transcription_list(const std::string& text) {
  std::vector<std::string> names;
  for (const std::string& t : split_list("--transcriptions", text)) {
    names.push_back(core::transcription_table().canonical("--transcriptions", t));
  }
  reject_repeats("--transcriptions", names);
  return names;
}

std::map<std::string, backends::OptionMap> parse_backend_options(const std::vector<std::string>& items,
                                                                 const std::vector<std::string>& backend_ids) {
  std::map<std::string, backends::OptionMap> out;
  for (const std::string& item : items) {
    const auto dot = item.find('.');
    const auto eq = item.find('=');
    if (dot == std::string::npos || eq == std::string::npos || dot == 0 || eq < dot + 2 || eq + 1 == item.size()) {
      throw core::ValidationError("--option", "expected backend.key=value (got '" + item + "')");
    }
    const std::string id = item.substr(0, dot);
    if (std::find(backend_ids.begin(), backend_ids.end(), id) == backend_ids.end()) {
      throw core::ValidationError("--option " + item.substr(0, eq),
                                  "backend '" + id + "' is not compared (--backends: " + join(backend_ids) + ")");
    }
    out[id].emplace_back(item.substr(dot + 1, eq - dot - 1), item.substr(eq + 1));
  }
  return out;
}

core::Trajectory read_guess_csv(const std::string& path, const core::Ocp& ocp, const core::Trajectory& grid) {
  core::Trajectory t = read_plan_csv(path, ocp.model());
  const Eigen::Index knots = ocp.horizon() + 1;
  if (t.x.cols() != knots) {
    throw core::ValidationError(path, "has " + std::to_string(t.x.cols()) + " knots, the problem " +
                                          std::to_string(knots) + " (horizon.knots)");
  }
  // A free-time problem's plan has its own duration (k T / N): any T is a guess.
  for (std::size_t k = 0; !ocp.has_free_initial_state() && k < t.t.size() && k < grid.t.size(); ++k) {
    // plan.csv writes t with 6 decimals.
    if (std::abs(t.t[k] - grid.t[k]) > 1e-6 * std::max(1.0, std::abs(grid.t[k]))) {
      throw core::ValidationError(path + ":" + std::to_string(k + 2),
                                  "column t: " + core::format_number(t.t[k]) + " is not the problem's knot time " +
                                      core::format_number(grid.t[k]) + " (horizon.dt)");
    }
  }
  t.t = grid.t;
  return t;
}

CompareCampaign::CompareCampaign(CompareOptions options) : options_(std::move(options)) {
  if (options_.scenarios.empty()) throw core::ValidationError("scenario", "at least one scenario is needed");
  if (options_.backends.empty()) throw core::ValidationError("--backends", "at least one backend is needed");
  if (options_.repeat < 1) throw core::ValidationError("--repeat", "must be >= 1 (got " + std::to_string(options_.repeat) + ")");
  if (options_.shards < 1 || options_.shard < 1 || options_.shard > options_.shards) {
    throw core::ValidationError("--shard", "needs 1 <= K <= M");
  }
  nlohmann::json scenarios_json = nlohmann::json::array();
  for (const std::string& name : options_.scenarios) {
    problems::Scenario s = problems::load_scenario(problems::resolve_scenario(name));
    core::Ocp ocp = problems::build_planning_ocp(s);
    core::Trajectory guess = problems::initial_guess(s, ocp);
    if (!options_.guess.empty()) guess = read_guess_csv(options_.guess, ocp, guess);
    scenarios_json.push_back({{"name", s.name},
                              {"file", s.file},
                              {"digest", core::hex64(core::fnv1a(problems::scenario_yaml(s)))}});
    scenarios_.push_back(std::move(s));
    ocps_.push_back(std::move(ocp));
    guesses_.push_back(std::move(guess));
  }
  std::set<std::string> names;
  for (const problems::Scenario& s : scenarios_) {
    if (!names.insert(s.name).second) throw core::ValidationError("scenario", "'" + s.name + "' given twice");
  }
  // Every backend is built for every scenario and transcription before anything is solved,
  // so a bad option key or value fails here, naming it.
  for (std::size_t si = 0; si < scenarios_.size(); ++si) {
    for (const std::string& id : options_.backends) {
      const auto probe = backends::make_solver(id, solver_config(options_, scenarios_[si], id, ""));
      std::vector<std::string> transcriptions{""};
      if (!probe->transcription().empty() && !options_.transcriptions.empty()) transcriptions = options_.transcriptions;
      for (const std::string& t : transcriptions) {
        const auto solver = backends::make_solver(id, solver_config(options_, scenarios_[si], id, t));
        CompareCase c;
        c.index = static_cast<int>(cases_.size());
        c.scenario = static_cast<int>(si);
        c.backend = id;
        c.transcription = solver->transcription();
        c.solver = c.transcription.empty() ? id : id + "/" + c.transcription;
        cases_.push_back(std::move(c));
      }
    }
  }
  nlohmann::json options_json = nlohmann::json::object();
  for (const auto& [id, list] : options_.options) {
    for (const auto& [key, value] : list) options_json[id][key] = value;
  }
  nlohmann::json guess_json = nullptr;
  if (!options_.guess.empty()) {
    std::ifstream in(options_.guess);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    guess_json = {{"file", options_.guess}, {"digest", core::hex64(core::fnv1a(text))}};
  }
  identity_ = {{"scenarios", scenarios_json},
               {"backends", options_.backends},
               {"transcriptions", options_.transcriptions},
               {"options", options_json},
               {"repeat", options_.repeat},
               {"guess", guess_json},
               {"cases", cases_.size()}};
}

std::vector<int> CompareCampaign::shard_cases() const {
  std::vector<int> out;
  for (const CompareCase& c : cases_) {
    if (in_shard(c.index, options_.shard, options_.shards)) out.push_back(c.index);
  }
  return out;
}

nlohmann::json CompareCampaign::solve(int index, core::Trajectory* plan) const {
  const CompareCase& c = cases_.at(static_cast<std::size_t>(index));
  const problems::Scenario& s = scenarios_[static_cast<std::size_t>(c.scenario)];
  const core::Ocp& ocp = ocps_[static_cast<std::size_t>(c.scenario)];
  const core::Trajectory& guess = guesses_[static_cast<std::size_t>(c.scenario)];
  nlohmann::json row = row_head(c, s.name);
  row["knots"] = ocp.horizon() + 1;
  row["repeat"] = options_.repeat;
  if (plan) *plan = {};
  const auto solver = backends::make_solver(c.backend, solver_config(options_, s, c.backend, c.transcription));
  // What solve() would refuse before solving is "unsupported", not a failure.
  std::string refusal;
  if (!solver->available()) {
    refusal = "backend " + c.backend + " is not available in this build";
  } else if (const backends::Support support = solver->supports(ocp); !support.ok) {
    refusal = support.explanation;
  } else if (ocp.has_soft_constraints() && !solver->handles_soft_constraints()) {
    refusal = "soft constraints are not priced by " + c.backend;
  }
  if (!refusal.empty()) {
    row["status"] = "unsupported";
    row["message"] = refusal;
    row["iterations_log"] = nlohmann::json::array();
    return row;
  }
  std::vector<double> times;
  backends::OcpResult first;
  for (int r = 0; r < options_.repeat; ++r) {
    backends::OcpResult result = solver->solve(ocp, guess);
    times.push_back(result.summary.solve_time_s);
    if (r == 0) first = std::move(result);
  }
  const nlohmann::json p = plan_json(s, ocp, first);
  for (const char* key : {"status", "message", "cost", "c_max", "kkt", "iterations", "iterations_log"}) row[key] = p[key];
  if (p.contains("al_outer_iterations")) row["al_outer_iterations"] = p["al_outer_iterations"];
  row["clearance_m"] = p["min_obstacle_clearance_m"];
  row["time_median_s"] = median(times);
  row["time_min_s"] = *std::min_element(times.begin(), times.end());
  row["time_max_s"] = *std::max_element(times.begin(), times.end());
  if (plan && first.trajectory.x.cols() == ocp.horizon() + 1 && first.trajectory.u.cols() == ocp.horizon()) {
    *plan = first.trajectory;
  }
  return row;
}

nlohmann::json crashed_compare_row(const CompareCase& c, const std::string& scenario, const std::string& reason) {
  nlohmann::json row = row_head(c, scenario);
  row["status"] = "crash";
  row["message"] = reason;
  row["iterations_log"] = nlohmann::json::array();
  return row;
}

std::string compare_discretization(const std::string& transcription) {
  return transcription == "collocation" ? "collocation" : "rk4";
}

void rank_compare_rows(std::vector<nlohmann::json>& rows) {
  std::map<std::string, double> best, best_same;  // by scenario; by scenario and discretization
  const auto same_key = [](const nlohmann::json& r) {
    return r.at("scenario").get<std::string>() + "\n" +
           compare_discretization(r.value("transcription", std::string()));
  };
  const auto lower = [](std::map<std::string, double>& m, const std::string& key, double v) {
    if (!m.count(key) || v < m[key]) m[key] = v;
  };
  for (nlohmann::json& r : rows) {
    r["solved"] = row_solved(r);
    r["discretization"] = compare_discretization(r.value("transcription", std::string()));
    const double cost = number_or_nan(r.value("cost", nlohmann::json()));
    if (!r["solved"].get<bool>() || !std::isfinite(cost)) continue;
    lower(best, r.at("scenario").get<std::string>(), cost);
    lower(best_same, same_key(r), cost);
  }
  const auto relative = [](double cost, double reference) {
    return (cost - reference) / std::max(1.0, std::abs(reference));
  };
  for (nlohmann::json& r : rows) {
    const auto it = best.find(r.at("scenario").get<std::string>());
    const double cost = number_or_nan(r.value("cost", nlohmann::json()));
    r["gap"] = nullptr;
    r["optimum"] = "";
    if (it == best.end() || !std::isfinite(cost)) continue;
    r["gap"] = relative(cost, it->second);
    const auto same = best_same.find(same_key(r));
    if (r["solved"].get<bool>() && same != best_same.end()) {
      r["optimum"] = relative(cost, same->second) <= kCompareSameOptimumGap ? "best" : "other";
    }
  }
}

nlohmann::json compare_scenario_summary(const std::vector<nlohmann::json>& rows) {
  nlohmann::json out = nlohmann::json::array();
  std::vector<std::string> order;
  std::map<std::string, nlohmann::json> by;
  for (const nlohmann::json& r : rows) {
    const std::string name = r.at("scenario").get<std::string>();
    if (!by.count(name)) {
      order.push_back(name);
      by[name] = {{"scenario", name},         {"rows", 0},           {"solved", 0},
                  {"unsupported", 0},         {"best_cost", nullptr}, {"best_solver", nullptr},
                  {"best_by_discretization", nlohmann::json::object()}, {"other_optima", nlohmann::json::array()}};
    }
    nlohmann::json& e = by[name];
    e["rows"] = e["rows"].get<int>() + 1;
    e["unsupported"] = e["unsupported"].get<int>() + (r.value("status", "") == "unsupported");
    if (!r.value("solved", false)) continue;
    e["solved"] = e["solved"].get<int>() + 1;
    const double cost = number_or_nan(r.value("cost", nlohmann::json()));
    if (e["best_cost"].is_null() || cost < e["best_cost"].get<double>()) {
      e["best_cost"] = cost;
      e["best_solver"] = r.at("solver");
    }
    nlohmann::json& same = e["best_by_discretization"][r.value("discretization", "rk4")];
    if (same.is_null() || cost < same["cost"].get<double>()) same = {{"cost", cost}, {"solver", r.at("solver")}};
    if (r.value("optimum", "") == "other") e["other_optima"].push_back(r.at("solver"));
  }
  for (const std::string& name : order) out.push_back(by[name]);
  return out;
}

std::string compare_csv(const std::vector<nlohmann::json>& rows) {
  std::string out;
  for (const std::string& c : kColumns) out += (out.empty() ? "" : ",") + c;
  out += "\n";
  for (const nlohmann::json& r : rows) {
    std::string line;
    for (std::size_t i = 0; i < kColumns.size(); ++i) {
      const std::string& c = kColumns[i];
      line += (i == 0 ? "" : ",") + csv_field(r.contains(c) ? csv_cell(r.at(c)) : "");
    }
    out += line + "\n";
  }
  return out;
}

nlohmann::json compare_document(const nlohmann::json& identity, const std::string& shard,
                                const std::vector<nlohmann::json>& rows) {
  std::vector<int> indices;
  for (const nlohmann::json& r : rows) indices.push_back(r.at("index").get<int>());
  return {{"campaign", identity},
          {"shard", shard},
          {"indices", indices},
          {"c_max_tolerance", kCompareFeasibilityTolerance},
          {"same_optimum_gap", kCompareSameOptimumGap},
          {"scenarios", compare_scenario_summary(rows)},
          {"rows", rows}};
}

nlohmann::json merge_compares(const std::vector<std::string>& dirs) {
  if (dirs.empty()) throw core::ValidationError("compare-merge", "no directories given");
  nlohmann::json identity;
  std::string first;
  std::map<int, std::pair<nlohmann::json, std::string>> rows;  // index -> (row, dir)
  for (const std::string& d : dirs) {
    const std::string path = d + "/compare.json";
    const nlohmann::json doc = read_json(path);
    if (!doc.contains("campaign") || !doc.contains("rows") || !doc["rows"].is_array()) {
      throw core::ValidationError(path, "not a compare.json (no campaign or rows)");
    }
    const nlohmann::json& id = doc["campaign"];
    if (identity.is_null()) {
      identity = id;
      first = d;
    } else {
      for (const auto& [key, value] : identity.items()) {
        if (!id.contains(key) || id[key] != value) {
          throw core::ValidationError("campaign." + key, d + " is a shard of another campaign: " +
                                                             (id.contains(key) ? id[key].dump() : "(none)") +
                                                             " there, " + value.dump() + " in " + first);
        }
      }
    }
    for (const nlohmann::json& r : doc["rows"]) {
      const int index = r.value("index", -1);
      if (index < 0 || index >= identity.value("cases", 0)) {
        throw core::ValidationError(path, "case " + std::to_string(index) + " is outside the campaign");
      }
      const auto [it, fresh] = rows.emplace(index, std::make_pair(r, d));
      if (!fresh) {
        throw core::ValidationError(path, "case " + std::to_string(index) + " was also run in " + it->second.second);
      }
    }
  }
  const int cases = identity.value("cases", 0);
  std::vector<int> missing;
  for (int i = 0; i < cases; ++i) {
    if (!rows.count(i)) missing.push_back(i);
  }
  if (!missing.empty()) {
    throw core::ValidationError("compare-merge", std::to_string(missing.size()) + " of " + std::to_string(cases) +
                                                     " cases missing (" + format_indices(missing) + ")");
  }
  std::vector<nlohmann::json> merged;
  for (auto& [index, row] : rows) merged.push_back(std::move(row.first));
  rank_compare_rows(merged);
  nlohmann::json doc = compare_document(identity, "merged", merged);
  doc["merged_from"] = dirs;
  return doc;
}

}  // namespace ocplab::control
