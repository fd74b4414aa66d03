#include "control/sweep.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "control/csv.hpp"
#include "core/validation.hpp"

namespace ocplab::control {
namespace {

/// The sweep.csv columns after index and the keys (the figures of each point).
const std::vector<std::string> kFigures = {
    "status",  "steps",      "wall_time_s", "p_rms",       "p_max",         "v_rms",           "att_rms",
    "att_max", "w_rms",      "fd_mean_s",   "fd_p50_s",    "fd_p99_s",      "fd_max_s",        "feedback_mean_s",
    "preparation_mean_s",    "min_obstacle_clearance_m",   "energy",        "non_optimal_steps", "off_fast_path_steps", "overshoot",
    "settling_time_s",       "shaft_energy_J",             "dir"};

/// Splits "v1,v2,[a,b],c" at the commas outside brackets.
std::vector<std::string> split_values(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  int depth = 0;
  for (char c : text) {
    if (c == '[' || c == '{') ++depth;
    if (c == ']' || c == '}') --depth;
    if (c == ',' && depth == 0) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace

std::vector<SweepAxis> parse_sets(const std::vector<std::string>& sets) {
  std::vector<SweepAxis> axes;
  std::set<std::string> seen;
  for (const std::string& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == s.size()) {
      throw core::ValidationError("--set", "expected key=v1,v2,... (got '" + s + "')");
    }
    SweepAxis a;
    a.key = s.substr(0, eq);
    a.values = split_values(s.substr(eq + 1));
    for (const std::string& v : a.values) {
      if (v.empty()) throw core::ValidationError("--set " + a.key, "empty value in '" + s + "'");
    }
    if (!seen.insert(a.key).second) throw core::ValidationError("--set " + a.key, "given twice");
    axes.push_back(std::move(a));
  }
  if (axes.empty()) throw core::ValidationError("--set", "at least one key=v1,v2,... is needed");
  return axes;
}

std::vector<Overrides> expand_grid(const std::vector<SweepAxis>& axes) {
  std::vector<Overrides> points{{}};
  for (const SweepAxis& a : axes) {
    std::vector<Overrides> next;
    for (const Overrides& p : points) {
      for (const std::string& v : a.values) {
        Overrides q = p;
        q.emplace_back(a.key, v);
        next.push_back(std::move(q));
      }
    }
    points = std::move(next);
  }
  return points;
}

problems::Scenario apply_overrides(const problems::Scenario& base, const Overrides& overrides,
                                   const std::string& field_prefix) {
  YAML::Node root;
  if (!base.source_yaml.empty()) {
    root = YAML::Load(base.source_yaml);
  } else if (!base.file.empty()) {
    root = YAML::LoadFile(base.file);
  } else {
    throw core::ValidationError("scenario", "overrides need the scenario's text (a scenario built in code has none)");
  }
  for (const auto& [key, value] : overrides) {
    const std::string field = field_prefix + key;
    std::vector<std::string> path;
    std::stringstream ss(key);
    for (std::string part; std::getline(ss, part, '.');) path.push_back(part);
    if (path.empty() || key.back() == '.' ||
        std::any_of(path.begin(), path.end(), [](const std::string& p) { return p.empty(); })) {
      throw core::ValidationError(field, "not a scenario path");
    }
    YAML::Node node = root;
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      if (!node[path[i]]) node[path[i]] = YAML::Node(YAML::NodeType::Map);
      if (!node[path[i]].IsMap()) {
        throw core::ValidationError(field, "'" + path[i] + "' is not a section");
      }
      node.reset(node[path[i]]);
    }
    try {
      node[path.back()] = YAML::Load(value);
    } catch (const YAML::Exception& e) {
      throw core::ValidationError(field, "value '" + value + "' is not YAML: " + e.what());
    }
  }
  YAML::Emitter out;
  out << root;
  try {
    problems::Scenario s = problems::load_scenario_from_string(out.c_str(), base.name);
    s.file = base.file;  // phases (simulation.then) resolve next to the original file
    return s;
  } catch (const core::ValidationError& e) {
    // "<name>:<line>: <field>: reason" -> name the overridden key.
    // The override whose path (or a parent of it) the loader names.
    const std::string what = e.what();
    for (const auto& [key, value] : overrides) {
      for (std::string prefix = key; !prefix.empty();) {
        if (what.find(" " + prefix + ":") != std::string::npos || what.find(" " + prefix + ".") != std::string::npos) {
          throw core::ValidationError(field_prefix + key, what);
        }
        const auto dot = prefix.rfind('.');
        prefix = dot == std::string::npos ? "" : prefix.substr(0, dot);
      }
    }
    throw core::ValidationError(field_prefix.empty() ? "scenario" : "--set", what);
  }
}

std::string sweep_csv(const std::vector<std::string>& keys, const std::vector<nlohmann::json>& rows) {
  std::string out = "index";
  for (const std::string& k : keys) out += "," + csv_field(k);
  for (const std::string& f : kFigures) out += "," + f;
  out += "\n";
  for (const nlohmann::json& r : rows) {
    out += std::to_string(r.at("index").get<int>());
    for (const std::string& k : keys) out += "," + csv_field(r.at("overrides").value(k, ""));
    for (const std::string& f : kFigures) out += "," + csv_field(r.contains(f) ? csv_cell(r.at(f)) : "");
    out += "\n";
  }
  return out;
}

std::string merge_sweeps(const std::vector<std::string>& dirs, nlohmann::json* info) {
  if (dirs.empty()) throw core::ValidationError("sweep-merge", "no directories given");
  nlohmann::json first;
  std::string header;
  std::map<int, std::pair<std::string, std::string>> rows;  // index -> (line, dir)
  for (const std::string& d : dirs) {
    std::ifstream js(d + "/sweep.json");
    if (!js) throw core::ValidationError(d, "no sweep.json (not a sweep directory)");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(js);
    } catch (const std::exception& e) {
      throw core::ValidationError(d + "/sweep.json", e.what());
    }
    if (first.is_null()) {
      first = j;
    } else if (j.value("scenario", "") != first.value("scenario", "") || j.value("keys", nlohmann::json()) != first["keys"] ||
               j.value("points", -1) != first.value("points", -1) || j.value("axes", nlohmann::json()) != first["axes"]) {
      throw core::ValidationError(d, "a shard of another sweep (scenario, keys, values or grid size differ)");
    }
    std::ifstream csv(d + "/sweep.csv");
    if (!csv) throw core::ValidationError(d, "no sweep.csv");
    std::string line;
    std::getline(csv, line);
    if (header.empty()) header = line;
    if (line != header) throw core::ValidationError(d + "/sweep.csv", "header differs from the other shards'");
    for (int n = 2; std::getline(csv, line); ++n) {
      if (line.empty()) continue;
      const std::vector<std::string> f = parse_csv_line(line);
      int index = -1;
      try {
        index = std::stoi(f.at(0));
      } catch (const std::exception&) {
        throw core::ValidationError(d + "/sweep.csv:" + std::to_string(n), "no point index");
      }
      if (index < 0 || index >= first.value("points", 0)) {
        throw core::ValidationError(d + "/sweep.csv:" + std::to_string(n),
                                    "point " + std::to_string(index) + " is outside the grid");
      }
      const auto [it, fresh] = rows.emplace(index, std::make_pair(line, d));
      if (!fresh) {
        throw core::ValidationError(d + "/sweep.csv:" + std::to_string(n),
                                    "point " + std::to_string(index) + " was also run in " + it->second.second);
      }
    }
  }
  const int points = first.value("points", 0);
  std::vector<int> missing;
  for (int i = 0; i < points; ++i) {
    if (rows.count(i) == 0) missing.push_back(i);
  }
  if (!missing.empty()) {
    throw core::ValidationError("sweep-merge", std::to_string(missing.size()) + " of " + std::to_string(points) +
                                                   " points missing (" + format_indices(missing) + ")");
  }
  std::string out = header + "\n";
  for (const auto& [index, row] : rows) out += row.first + "\n";
  if (info) {
    *info = first;
    (*info)["shard"] = "merged";
    (*info)["merged_from"] = dirs;
  }
  return out;
}

}  // namespace ocplab::control
