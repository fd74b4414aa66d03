#include "control/montecarlo.hpp"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "control/flight.hpp"
#include "control/process_pool.hpp"
#include "control/run_files.hpp"
#include "control/shard.hpp"
#include "core/option_table.hpp"
#include "core/validation.hpp"

namespace ocplab::control {
namespace {

double duration_of(const problems::Scenario& s) {
  return s.simulation.duration > 0.0 ? s.simulation.duration : (s.knots - 1) * s.dt;
}

nlohmann::json quantiles(std::vector<double> v) {
  if (v.empty()) return {{"count", 0}, {"median", nullptr}, {"p99", nullptr}, {"max", nullptr}};
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
    return v[std::min(v.size() - 1, k)];
  };
  return {{"count", v.size()}, {"median", at(0.5)}, {"p99", at(0.99)}, {"max", v.back()}};
}

MonteCarloRun run_from_json(const nlohmann::json& j) {
  MonteCarloRun r;
  const auto num = [&](const char* key) {
    return j.at(key).is_number() ? j.at(key).get<double>() : std::numeric_limits<double>::quiet_NaN();
  };
  r.index = j.at("index").get<int>();
  r.status = j.at("status").get<std::string>();
  r.message = j.at("message").get<std::string>();
  r.fault = j.at("fault").get<std::string>();
  r.steps = j.at("steps").get<int>();
  r.fallback_steps = j.at("fallback_steps").get<int>();
  r.infeasible_open_loop_steps = j.at("infeasible_open_loop_steps").get<int>();
  r.relaxed_steps = j.at("relaxed_steps").get<int>();
  r.soft_active_steps = j.at("soft_active_steps").get<int>();
  r.max_slack = j.at("max_slack").get<double>();
  r.recovery_steps = j.at("recovery_steps").get<int>();
  r.recovered = j.at("recovered").get<bool>();
  r.silent_nan = j.at("silent_nan").get<int>();
  r.p_rms = num("p_rms");
  r.p_max = num("p_max");
  r.att_max = num("att_max");
  r.clearance = j.at("clearance").is_number() ? j.at("clearance").get<double>() : std::numeric_limits<double>::infinity();
  r.wall_time_s = j.at("wall_time_s").get<double>();
  return r;
}

}  // namespace

nlohmann::json monte_carlo_run_json(const MonteCarloRun& r) {
  return {{"index", r.index},
          {"status", r.status},
          {"message", r.message},
          {"fault", r.fault},
          {"steps", r.steps},
          {"fallback_steps", r.fallback_steps},
          {"infeasible_open_loop_steps", r.infeasible_open_loop_steps},
          {"relaxed_steps", r.relaxed_steps},
          {"soft_active_steps", r.soft_active_steps},
          {"max_slack", r.max_slack},
          {"recovery_steps", r.recovery_steps},
          {"recovered", r.recovered},
          {"silent_nan", r.silent_nan},
          {"p_rms", std::isfinite(r.p_rms) ? nlohmann::json(r.p_rms) : nlohmann::json(nullptr)},
          {"p_max", std::isfinite(r.p_max) ? nlohmann::json(r.p_max) : nlohmann::json(nullptr)},
          {"att_max", std::isfinite(r.att_max) ? nlohmann::json(r.att_max) : nlohmann::json(nullptr)},
          {"clearance", std::isfinite(r.clearance) ? nlohmann::json(r.clearance) : nlohmann::json(nullptr)},
          {"wall_time_s", r.wall_time_s}};
}

Perturbation draw_perturbation(const problems::Scenario& s, unsigned long long seed, int index,
                                    double deadline_s, double fault_probability) {
  std::seed_seq sequence{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                         static_cast<std::uint32_t>(index)};
  std::mt19937_64 rng(sequence);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Perturbation p;
  // The initial error on the model's tangent space, group by group: 5 cm on p, 2 cm/s on v,
  // 0.02 rad on the orientation, 0.01 (rad/s) on w and any other group.
  const core::Model& model = *s.model.model;
  const TrackingErrors groups(model);
  p.initial_error.resize(model.ndx());
  for (int g = 0, k = 0; g < groups.size(); ++g) {
    const std::string& label = groups.labels()[static_cast<std::size_t>(g)];
    const double sigma = label == "p" ? 0.05 : label == "v" || label == kAttitudeLabel ? 0.02 : 0.01;
    const int size = groups.group(g).kind == core::GroupKind::quaternion ? 3 : groups.group(g).size;
    for (int i = 0; i < size; ++i) p.initial_error[k++] = sigma * normal(rng);
  }
  p.payload_scale = 0.7 + 0.6 * uniform(rng);
  for (int i = 0; i < 3; ++i) p.force[i] = 0.03 * normal(rng);
  for (int i = 0; i < 3; ++i) p.torque[i] = 0.003 * normal(rng);
  p.noise = control::MeasurementNoise{1e-3, 1e-3, 1e-3, 1e-3};
  p.seed = seed * 1000003ULL + static_cast<unsigned long long>(index);
  p.deadline_s = deadline_s;
  if (uniform(rng) < fault_probability) {
    const double d = duration_of(s);
    Fault f;
    f.kind = static_cast<Fault::Kind>(std::min(4, static_cast<int>(5.0 * uniform(rng))));
    f.t_start = std::round((0.1 + 0.6 * uniform(rng)) * d / s.controller.ts) * s.controller.ts;
    const double length = f.kind == Fault::Kind::rotor_stuck ? 0.5 + 2.5 * uniform(rng) : 0.3 + 1.7 * uniform(rng);
    f.t_end = f.t_start + std::max(s.controller.ts, std::round(length / s.controller.ts) * s.controller.ts);
    const FaultTarget target = flight_for(s).fault_target(s);
    f.vehicle = target.actuator;
    f.rotor = std::min(target.inputs - 1, static_cast<int>(target.inputs * uniform(rng)));
    f.stall_s = 2.0 * deadline_s;
    p.faults.push_back(f);
  }
  // The generic plant's disturbance (drawn last, so the draws above do not depend on
  // the family): an input bias of 1 % of each finite input range.
  p.input_bias = Eigen::VectorXd::Zero(model.nu());
  for (int i = 0; i < model.nu(); ++i) {
    const double range = s.bounds.input_upper[i] - s.bounds.input_lower[i];
    p.input_bias[i] = std::isfinite(range) ? 0.01 * range * normal(rng) : 0.0;
  }
  return p;
}

MonteCarloRun summarize_run(int index, const Perturbation& pert, const ExperimentResult& r,
                            double recovery_error_m) {
  MonteCarloRun out;
  out.index = index;
  out.status = std::string(core::to_string(r.status.code));
  out.message = r.status.message;
  out.steps = r.summary.steps;
  out.p_rms = r.summary.error("p").rms;
  out.p_max = r.summary.error("p").max;
  out.att_max = r.summary.error(kAttitudeLabel).max;
  out.clearance = r.summary.min_obstacle_clearance_m;
  out.wall_time_s = r.wall_time_s;
  for (const LoopRecord& rec : r.records) {
    if (backends::rti::is_open_loop(rec.step.source)) {
      ++out.fallback_steps;
      if (rec.step.status == core::StatusCode::qp_infeasible) ++out.infeasible_open_loop_steps;
    }
    if (rec.step.source == backends::rti::ControlSource::relaxed) ++out.relaxed_steps;
    if (rec.step.max_slack > kSoftActiveSlack) ++out.soft_active_steps;
    out.max_slack = std::max(out.max_slack, rec.step.max_slack);
    if (!rec.u.allFinite() || !rec.x.allFinite()) ++out.silent_nan;
  }
  if (r.status.ok() && !(std::isfinite(out.p_rms) && std::isfinite(out.p_max) && std::isfinite(out.att_max))) {
    ++out.silent_nan;  // a successful run must not report NaN figures
  }
  if (!pert.faults.empty()) {
    const Fault& f = pert.faults.front();
    out.fault = control::to_string(f.kind);
    // Recovered: every controller back on its QP solution with e_p below the
    // threshold (recovery_error_m, or 1.5x the error of the 2 s before the fault).
    double before = 0.0;
    for (const LoopRecord& rec : r.records) {
      if (rec.t >= f.t_start - 2.0 && rec.t + 1e-9 < f.t_start) before = std::max(before, rec.e_p);
    }
    const double threshold = std::max(recovery_error_m, 1.5 * before);
    out.recovered = false;
    int ticks = 0;
    for (std::size_t i = 0; i < r.records.size();) {
      std::size_t j = i;
      bool good = true;
      while (j < r.records.size() && r.records[j].t == r.records[i].t) {
        good = good && r.records[j].step.source == backends::rti::ControlSource::optimal &&
               r.records[j].e_p <= threshold;
        ++j;
      }
      if (r.records[i].t + 1e-9 >= f.t_end) {
        if (good) {
          out.recovered = true;
          out.recovery_steps = ticks;
          break;
        }
        ++ticks;
      }
      i = j;
    }
    // A fault that the run did not live to see the end of does not count either way.
    if (!out.recovered && (r.records.empty() || r.records.back().t + 1e-9 < f.t_end)) out.recovered = true;
  }
  return out;
}

double campaign_deadline(const problems::Scenario& scenario, const MonteCarloOptions& o) {
  if (!(o.deadline_s >= 0.0)) throw core::ValidationError("deadline", "must be >= 0 (0: the scenario's)");
  const double deadline = o.deadline_s > 0.0                    ? o.deadline_s
                          : scenario.controller.deadline_s > 0.0 ? scenario.controller.deadline_s
                                                                 : 0.25 * scenario.controller.ts;
  if (!(deadline < scenario.controller.ts)) throw core::ValidationError("deadline", "must be shorter than controller.ts");
  return deadline;
}

nlohmann::json perturbation_json(const Perturbation& p) {
  const auto vec = [](const auto& v) {
    std::vector<double> out(static_cast<std::size_t>(v.size()));
    for (Eigen::Index i = 0; i < v.size(); ++i) out[static_cast<std::size_t>(i)] = v[i];
    return out;
  };
  nlohmann::json j;
  j["initial_error"] = vec(p.initial_error);
  j["payload_scale"] = p.payload_scale;
  j["force"] = vec(p.force);
  j["input_bias"] = vec(p.input_bias);
  j["torque"] = vec(p.torque);
  j["noise"] = p.noise ? nlohmann::json{{"p", p.noise->p}, {"v", p.noise->v}, {"theta", p.noise->theta}, {"w", p.noise->w}}
                       : nlohmann::json(nullptr);
  j["seed"] = p.seed ? nlohmann::json(*p.seed) : nlohmann::json(nullptr);
  j["deadline_s"] = p.deadline_s ? nlohmann::json(*p.deadline_s) : nlohmann::json(nullptr);
  nlohmann::json faults = nlohmann::json::array();
  for (const Fault& f : p.faults) {
    faults.push_back({{"kind", control::to_string(f.kind)},
                      {"t_start", f.t_start},
                      {"t_end", f.t_end},
                      {"controller", f.controller},
                      {"vehicle", f.vehicle},
                      {"rotor", f.rotor},
                      {"stall_s", f.stall_s}});
  }
  j["faults"] = faults;
  return j;
}

void check_campaign(const problems::Scenario& scenario, const MonteCarloOptions& o) {
  if (o.runs < 1) throw core::ValidationError("runs", "must be >= 1");
  if (o.jobs < 1) throw core::ValidationError("jobs", "must be >= 1");
  if (!(o.fault_probability >= 0.0 && o.fault_probability <= 1.0)) {
    throw core::ValidationError("fault_probability", "must lie in [0, 1]");
  }
  if (o.shards < 1 || o.shard < 1 || o.shard > o.shards) {
    throw core::ValidationError("--shard", "needs 1 <= K <= M (got " + std::to_string(o.shard) + "/" +
                                               std::to_string(o.shards) + ")");
  }
  (void)campaign_deadline(scenario, o);
}

MonteCarloReplay replay_monte_carlo_run(const problems::Scenario& scenario, const PlanProvider& planner,
                                        const MonteCarloOptions& o, int index) {
  if (index < 0) throw core::ValidationError("replay", "must be a run index >= 0");
  check_campaign(scenario, o);
  MonteCarloReplay out;
  out.perturbation = draw_perturbation(scenario, o.seed, index, campaign_deadline(scenario, o), o.fault_probability);
  control::ExperimentOptions eo;
  eo.perturbation = out.perturbation;
  out.result = control::run_experiment(scenario, planner, eo);
  out.run = summarize_run(index, out.perturbation, out.result, o.recovery_error_m);
  return out;
}

nlohmann::json run_monte_carlo(const problems::Scenario& scenario, const PlanProvider& planner,
                               const MonteCarloOptions& o, std::vector<MonteCarloRun>* runs_out) {
  check_campaign(scenario, o);
  const double deadline = campaign_deadline(scenario, o);
  // Plans are solved (or read) once, here, before any fork.
  std::map<std::string, backends::OcpResult> plans;
  const auto remember = [&](const problems::Scenario& s) {
    if (s.simulation.reference == problems::Scenario::Simulation::Reference::plan) plans.emplace(s.name, planner(s));
  };
  remember(scenario);
  if (!scenario.simulation.then.empty()) remember(control::load_next_phase(scenario));
  const PlanProvider cached = [&](const problems::Scenario& s) {
    const auto it = plans.find(s.name);
    return it != plans.end() ? it->second : planner(s);
  };

  const std::vector<int> mine = shard_runs(o.runs, o.shard, o.shards);
  const int count = static_cast<int>(mine.size());
  std::vector<MonteCarloRun> runs(mine.size());
  int done = 0;
  const auto work = [&](int slot) {
    const int index = mine[static_cast<std::size_t>(slot)];
    if (o.child_hook) o.child_hook(index);
    MonteCarloRun r;
    try {
      const Perturbation pert = draw_perturbation(scenario, o.seed, index, deadline, o.fault_probability);
      control::ExperimentOptions eo;
      eo.perturbation = pert;
      r = summarize_run(index, pert, control::run_experiment(scenario, cached, eo), o.recovery_error_m);
    } catch (const std::exception& e) {
      r.index = index;
      r.status = "exception";
      r.message = e.what();
    }
    return monte_carlo_run_json(r).dump() + "\n";
  };
  run_forked(count, o.jobs, work, [&](const ChildResult& c) {
    const int index = mine[static_cast<std::size_t>(c.index)];
    MonteCarloRun r;
    bool parsed = false;
    if (!c.crashed) {
      try {
        r = run_from_json(nlohmann::json::parse(c.output));
        parsed = r.index == index;
      } catch (const std::exception&) {
        parsed = false;
      }
    }
    if (!parsed) {
      r = MonteCarloRun{};
      r.status = "crash";
      r.message = c.crashed ? c.message : "unreadable result";
    }
    r.index = index;
    runs[static_cast<std::size_t>(c.index)] = r;
    ++done;
    if (o.progress) o.progress(done, count);
  });
  nlohmann::json j = monte_carlo_summary(campaign_identity(scenario, o), o.shard, o.shards, runs);
  if (runs_out) *runs_out = std::move(runs);
  return j;
}

std::vector<int> shard_runs(int runs, int shard, int shards) {
  std::vector<int> out;
  for (int i = shard - 1; i < runs; i += shards) out.push_back(i);
  return out;
}

nlohmann::json campaign_identity(const problems::Scenario& scenario, const MonteCarloOptions& o) {
  return {{"scenario", scenario.name},
          {"scenario_digest", core::hex64(core::fnv1a(problems::scenario_yaml(scenario)))},
          {"runs", o.runs},
          {"seed", o.seed},
          {"deadline_s", campaign_deadline(scenario, o)},
          {"fault_probability", o.fault_probability},
          {"recovery_error_m", o.recovery_error_m}};
}

nlohmann::json monte_carlo_summary(const nlohmann::json& identity, int shard, int shards,
                                   const std::vector<MonteCarloRun>& runs) {
  nlohmann::json j = identity;
  j["shard"] = std::to_string(shard) + "/" + std::to_string(shards);
  j["shard_runs"] = runs.size();
  std::map<std::string, int> status_counts;
  std::map<std::string, std::vector<const MonteCarloRun*>> by_fault;
  std::vector<double> fallback, recovery, p_rms, p_max, att_max, clearance, wall, soft_active, max_slack;
  int crashes = 0, silent = 0, not_recovered = 0, infeasible_open_loop = 0, relaxed = 0;
  nlohmann::json crashed = nlohmann::json::array();
  for (const MonteCarloRun& r : runs) {
    ++status_counts[r.status];
    if (r.status == "crash") {
      ++crashes;
      crashed.push_back({{"index", r.index}, {"message", r.message}});
    }
    silent += r.silent_nan;
    fallback.push_back(r.fallback_steps);
    infeasible_open_loop += r.infeasible_open_loop_steps;
    relaxed += r.relaxed_steps;
    soft_active.push_back(r.soft_active_steps);
    max_slack.push_back(r.max_slack);
    if (!r.fault.empty()) {
      by_fault[r.fault].push_back(&r);
      if (r.recovery_steps >= 0) recovery.push_back(r.recovery_steps);
      if (!r.recovered) ++not_recovered;
    }
    if (std::isfinite(r.p_rms)) p_rms.push_back(r.p_rms);
    if (std::isfinite(r.p_max)) p_max.push_back(r.p_max);
    if (std::isfinite(r.att_max)) att_max.push_back(r.att_max);
    if (std::isfinite(r.clearance)) clearance.push_back(r.clearance);
    wall.push_back(r.wall_time_s);
  }
  j["status_counts"] = status_counts;
  j["crashes"] = crashes;
  j["crashed_runs"] = crashed;
  j["silent_nan"] = silent;
  j["fallback_steps"] = quantiles(fallback);
  j["infeasible_open_loop_steps"] = infeasible_open_loop;  // summed over the runs
  j["relaxed_steps"] = relaxed;                            // summed over the runs
  j["soft_active_steps"] = quantiles(soft_active);
  j["max_slack"] = quantiles(max_slack);
  nlohmann::json rec = quantiles(recovery);
  rec["not_recovered"] = not_recovered;
  j["recovery_steps"] = rec;
  j["tracking"] = {{"p_rms", quantiles(p_rms)}, {"p_max", quantiles(p_max)}, {"att_max", quantiles(att_max)}};
  nlohmann::json cl = quantiles(clearance);
  cl["min"] = clearance.empty() ? nlohmann::json(nullptr) : nlohmann::json(*std::min_element(clearance.begin(), clearance.end()));
  cl["penetrations"] = std::count_if(clearance.begin(), clearance.end(), [](double c) { return c < 0.0; });
  j["min_obstacle_clearance_m"] = cl;
  j["wall_time_s"] = quantiles(wall);
  nlohmann::json faults = nlohmann::json::object();
  for (const auto& [kind, list] : by_fault) {
    std::vector<double> rs;
    std::map<std::string, int> sc;
    int unrec = 0;
    for (const MonteCarloRun* r : list) {
      if (r->recovery_steps >= 0) rs.push_back(r->recovery_steps);
      if (!r->recovered) ++unrec;
      ++sc[r->status];
    }
    faults[kind] = {{"runs", list.size()}, {"recovery_steps", quantiles(rs)}, {"not_recovered", unrec},
                    {"status_counts", sc}};
  }
  j["faults"] = faults;
  return j;
}

std::string monte_carlo_csv(const std::vector<MonteCarloRun>& runs) {
  std::string out =
      "run,status,fault,steps,fallback_steps,recovery_steps,recovered,silent_nan,p_rms,p_max,att_max,clearance,"
      "wall_time_s,infeasible_open_loop_steps,relaxed_steps,soft_active_steps,max_slack,message\n";
  char buf[256];
  for (const MonteCarloRun& r : runs) {
    std::string msg = r.message;
    std::replace(msg.begin(), msg.end(), ',', ';');
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    std::snprintf(buf, sizeof buf, "%d,%s,%s,%d,%d,%d,%d,%d,%.6g,%.6g,%.6g,%.6g,%.4f,%d,%d,%d,%.6g,", r.index,
                  r.status.c_str(), r.fault.c_str(), r.steps, r.fallback_steps, r.recovery_steps, r.recovered ? 1 : 0,
                  r.silent_nan, r.p_rms, r.p_max, r.att_max, r.clearance, r.wall_time_s, r.infeasible_open_loop_steps,
                  r.relaxed_steps, r.soft_active_steps, r.max_slack);
    out += buf + msg + "\n";
  }
  return out;
}

std::string monte_carlo_jsonl(const std::vector<MonteCarloRun>& runs) {
  std::string out;
  for (const MonteCarloRun& r : runs) out += monte_carlo_run_json(r).dump() + "\n";
  return out;
}

void write_monte_carlo_directory(const std::string& dir, const nlohmann::json& summary,
                                 const std::vector<MonteCarloRun>& runs) {
  make_directory(dir);
  // The summary goes first and comes back last: a directory with a summary is complete.
  std::filesystem::remove(dir + "/montecarlo_summary.json");
  write_file_atomically(dir + "/runs.jsonl", monte_carlo_jsonl(runs));
  write_file_atomically(dir + "/runs.csv", monte_carlo_csv(runs));
  write_file_atomically(dir + "/montecarlo_summary.json", summary.dump(2) + "\n");
}

nlohmann::json merge_monte_carlo(const std::vector<std::string>& dirs, std::vector<MonteCarloRun>* runs_out) {
  if (dirs.empty()) throw core::ValidationError("montecarlo-merge", "no directories given");
  static const char* const kIdentity[] = {"scenario",          "scenario_digest",  "runs", "seed", "deadline_s",
                                          "fault_probability", "recovery_error_m"};
  nlohmann::json identity;
  std::string first;
  std::map<int, MonteCarloRun> by_index;
  std::map<int, std::vector<std::string>> seen;  // run -> the directories that hold it
  for (const std::string& d : dirs) {
    const std::string summary_file = d + "/montecarlo_summary.json";
    std::ifstream in(summary_file);
    if (!in) throw core::ValidationError(d, "no montecarlo_summary.json (not a finished campaign directory)");
    nlohmann::json s;
    try {
      s = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
      throw core::ValidationError(summary_file, e.what());
    }
    nlohmann::json id = nlohmann::json::object();
    for (const char* key : kIdentity) {
      if (!s.contains(key)) {
        throw core::ValidationError(summary_file, std::string("no ") + key +
                                                      " (written before ocplab montecarlo had shards?)");
      }
      id[key] = s[key];
    }
    if (identity.is_null()) {
      identity = id;
      first = d;
    }
    for (const char* key : kIdentity) {
      if (id[key] != identity[key]) {
        throw core::ValidationError(key, d + " is a shard of another campaign: " + id[key].dump() + " there, " +
                                             identity[key].dump() + " in " + first);
      }
    }
    std::pair<int, int> shard;
    try {
      shard = parse_shard(s.value("shard", std::string()));
    } catch (const core::ValidationError& e) {
      throw core::ValidationError(summary_file, std::string("shard: ") + e.what());
    }
    const int runs = identity["runs"].get<int>();
    std::ifstream jl(d + "/runs.jsonl");
    if (!jl) throw core::ValidationError(d, "no runs.jsonl");
    std::string line;
    int lines = 0;
    for (int n = 1; std::getline(jl, line); ++n) {
      if (line.empty()) continue;
      const std::string where = d + "/runs.jsonl:" + std::to_string(n);
      MonteCarloRun r;
      try {
        r = run_from_json(nlohmann::json::parse(line));
      } catch (const std::exception& e) {
        throw core::ValidationError(where, e.what());
      }
      if (r.index < 0 || r.index >= runs || !in_shard(r.index, shard.first, shard.second)) {
        throw core::ValidationError(where, "run " + std::to_string(r.index) + " is not a run of shard " +
                                               s["shard"].get<std::string>() + " of " + std::to_string(runs) +
                                               " runs");
      }
      ++lines;
      seen[r.index].push_back(d);
      by_index.emplace(r.index, std::move(r));
    }
    if (lines != s.value("shard_runs", -1)) {
      throw core::ValidationError(d + "/runs.jsonl", std::to_string(lines) + " runs, the summary says " +
                                                         s.value("shard_runs", nlohmann::json(nullptr)).dump());
    }
  }
  std::vector<int> repeated, missing;
  std::string repeated_where;
  for (const auto& [index, where] : seen) {
    if (where.size() < 2) continue;
    if (repeated.empty()) {
      for (const std::string& w : where) repeated_where += (repeated_where.empty() ? "" : ", ") + w;
    }
    repeated.push_back(index);
  }
  const int runs = identity["runs"].get<int>();
  if (!repeated.empty()) {
    throw core::ValidationError("montecarlo-merge", std::to_string(repeated.size()) + " of " + std::to_string(runs) +
                                                        " runs repeated (" + format_indices(repeated) + "; run " +
                                                        std::to_string(repeated.front()) + " in " + repeated_where + ")");
  }
  for (int i = 0; i < runs; ++i) {
    if (by_index.count(i) == 0) missing.push_back(i);
  }
  if (!missing.empty()) {
    throw core::ValidationError("montecarlo-merge", std::to_string(missing.size()) + " of " + std::to_string(runs) +
                                                        " runs missing (" + format_indices(missing) + ")");
  }
  std::vector<MonteCarloRun> runs_list;
  runs_list.reserve(by_index.size());
  for (auto& [index, r] : by_index) runs_list.push_back(std::move(r));
  nlohmann::json j = monte_carlo_summary(identity, 1, 1, runs_list);
  j["merged_from"] = dirs;
  if (runs_out) *runs_out = std::move(runs_list);
  return j;
}

}  // namespace ocplab::control
