// `ocplab compare` and `ocplab compare-merge` (control/compare.hpp).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <tuple>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "control/compare.hpp"
#include "control/plan_output.hpp"
#include "control/process_pool.hpp"
#include "control/run_files.hpp"
#include "control/shard.hpp"

namespace ocplab::apps {
namespace {

namespace fs = std::filesystem;

/// compare.json and compare.csv of `rows` (ranked here), written whole; one line per scenario printed.
void write_compare_tables(const std::string& dir, const nlohmann::json& identity, const std::string& shard,
                          std::vector<nlohmann::json> rows, const nlohmann::json* merged_from = nullptr,
                          bool quiet = false) {
  control::rank_compare_rows(rows);
  nlohmann::json doc = control::compare_document(identity, shard, rows);
  if (merged_from) doc["merged_from"] = *merged_from;
  control::write_file_atomically(dir + "/compare.json", doc.dump(2) + "\n");
  control::write_file_atomically(dir + "/compare.csv", control::compare_csv(rows));
  for (const nlohmann::json& e : doc["scenarios"]) {
    if (quiet) break;
    std::string line = "  " + e["scenario"].get<std::string>() + ": " + std::to_string(e["solved"].get<int>()) +
                       " of " + std::to_string(e["rows"].get<int>()) + " solved";
    if (e["unsupported"].get<int>() > 0) line += " (" + std::to_string(e["unsupported"].get<int>()) + " unsupported)";
    if (!e["best_cost"].is_null()) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.10g", e["best_cost"].get<double>());
      line += ", best cost " + std::string(buf) + " (" + e["best_solver"].get<std::string>() + ")";
    }
    if (!e["other_optima"].empty()) {
      std::string others;
      for (const auto& s : e["other_optima"]) others += (others.empty() ? "" : ", ") + s.get<std::string>();
      line += "; other local optima: " + others;
    }
    std::printf("%s\n", line.c_str());
  }
}

}  // namespace

CompareOutcome compare(const CompareArgs& args, bool quiet) {
  control::CompareOptions o;
  o.scenarios = args.scenarios;
  o.backends = control::parse_backend_list(args.backends);
  if (!args.transcriptions.empty()) o.transcriptions = control::parse_transcription_list(args.transcriptions);
  o.options = control::parse_backend_options(args.options, o.backends);
  o.repeat = args.repeat;
  o.guess = args.guess;
  std::tie(o.shard, o.shards) = control::parse_shard(args.shard);
  if (args.jobs < 1) throw core::ValidationError("--jobs", "must be >= 1 (got " + std::to_string(args.jobs) + ")");
  // Everything is loaded and every backend built (options checked) before anything runs.
  const control::CompareCampaign campaign(o);
  const std::vector<int> mine = campaign.shard_cases();
  const std::string dir = args.out.empty() ? "results/compare" : args.out;
  control::make_directory(dir);
  for (const char* f : {"compare.csv", "compare.json"}) fs::remove(dir + "/" + f);
  fs::remove_all(dir + "/plans");
  control::make_directory(dir + "/plans");
  if (!quiet) {
    std::printf("compare: %zu scenarios x %zu backends: %zu cases (shard %s: %zu here), %d repeats, %d jobs -> %s\n",
                campaign.scenarios().size(), o.backends.size(), campaign.cases().size(), args.shard.c_str(),
                mine.size(), o.repeat, args.jobs, dir.c_str());
    std::fflush(stdout);
  }
  std::vector<nlohmann::json> rows(mine.size());
  const bool tty = !quiet && stdout_is_terminal();
  int done = 0;
  const auto work = [&](int j) {
    const int index = mine[static_cast<std::size_t>(j)];
    core::Trajectory plan;
    nlohmann::json row = campaign.solve(index, &plan);
    row["plan"] = "";
    if (plan.x.cols() > 0) {
      const control::CompareCase& c = campaign.cases()[static_cast<std::size_t>(index)];
      const std::string file = "plans/row_" + std::to_string(index) + ".csv";
      const core::Model& model = *campaign.scenarios()[static_cast<std::size_t>(c.scenario)].model.model;
      control::write_file_atomically(dir + "/" + file, control::plan_csv(model, plan));
      row["plan"] = file;
    }
    return row.dump() + "\n";
  };
  int crashes = 0;
  control::run_forked(static_cast<int>(mine.size()), args.jobs, work, [&](const control::ChildResult& r) {
    const int index = mine[static_cast<std::size_t>(r.index)];
    const control::CompareCase& c = campaign.cases()[static_cast<std::size_t>(index)];
    const std::string& scenario = campaign.scenarios()[static_cast<std::size_t>(c.scenario)].name;
    nlohmann::json row;
    if (!r.crashed) {
      try {
        row = nlohmann::json::parse(r.output);
      } catch (const std::exception&) {
        row = nlohmann::json::object();
      }
    }
    if (r.crashed || !row.contains("status")) {
      row = control::crashed_compare_row(c, scenario, r.crashed ? r.message : "no result");
      ++crashes;
    }
    rows[static_cast<std::size_t>(r.index)] = row;
    ++done;
    if (tty) {
      std::printf("\r  %d / %zu cases", done, mine.size());
      std::fflush(stdout);
    }
  });
  if (tty) std::printf("\n");
  write_compare_tables(dir, campaign.identity(), args.shard, rows, nullptr, quiet);
  if (!quiet) std::printf("wrote %s/compare.csv and compare.json (%d crashed)\n", dir.c_str(), crashes);
  return {dir, crashes};
}

int run_compare(const CompareArgs& args) {
  return run_guarded([&] { return compare(args, false).crashes == 0 ? 0 : 1; });
}

int run_compare_merge(const CompareMergeArgs& args) {
  return run_guarded([&] {
    const nlohmann::json merged = control::merge_compares(args.dirs);
    control::make_directory(args.out);
    control::make_directory(args.out + "/plans");
    for (const std::string& d : args.dirs) {
      std::error_code ec;
      for (const auto& entry : fs::directory_iterator(d + "/plans", ec)) {
        if (!entry.is_regular_file()) continue;
        std::ifstream in(entry.path());
        const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        control::write_file_atomically(args.out + "/plans/" + entry.path().filename().string(), text);
      }
    }
    write_compare_tables(args.out, merged["campaign"], "merged", merged["rows"].get<std::vector<nlohmann::json>>(),
                         &merged["merged_from"]);
    std::printf("merged %zu shards (%zu cases) into %s/compare.csv\n", args.dirs.size(), merged["rows"].size(),
                args.out.c_str());
    return 0;
  });
}

void register_compare_commands(CLI::App& app) {
  add_command(app, "compare",
              "Plans every scenario with every backend (and transcription) from the same guess: DIR/compare.csv, "
              "DIR/compare.json, DIR/plans/",
              run_compare, [](CLI::App& cmd, CompareArgs& args) {
                cmd.add_option("scenarios", args.scenarios, "Scenario files or shipped names")->required();
                cmd.add_option("--backends", args.backends,
                               "Comma-separated backend ids (default ipopt,altro,nlopt-slsqp,rti)");
                cmd.add_option("--transcriptions", args.transcriptions,
                               "Comma-separated transcriptions for ipopt and nlopt-slsqp (default: each one's own)");
                cmd.add_option("--repeat", args.repeat, "Solves per case; times are their median, min and max (default 1)");
                cmd.add_option("--jobs", args.jobs, "Cases solved in parallel, each in its own process (default 1)");
                cmd.add_option("--option", args.options, "backend.key=value: a backend option; repeat for more");
                cmd.add_option("--guess", args.guess,
                               "A plan.csv as the initial guess of every scenario (default: each scenario's own)");
                cmd.add_option("--shard", args.shard, "K/M: solve only the cases i with i % M == K - 1 (default 1/1)");
                cmd.add_option("--out", args.out, "Output directory (default: results/compare)");
              });
  add_command(app, "compare-merge", "Joins the shard directories of one compare into one table", run_compare_merge,
              [](CLI::App& cmd, CompareMergeArgs& args) {
                cmd.add_option("dirs", args.dirs, "Shard directories (each written by ocplab compare --shard K/M)")
                    ->required();
                cmd.add_option("--out", args.out, "Output directory")->required();
              });
}

}  // namespace ocplab::apps
