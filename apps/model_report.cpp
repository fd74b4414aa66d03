#include "apps/model_report.hpp"

#include "problems/freeflyer/assembly_report.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "core/validation.hpp"
#include "problems/freeflyer/assembly_spec.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/scenario.hpp"

namespace ocplab::apps {
namespace {

std::string format_matrix(const Eigen::MatrixXd& m, const char* const* row_labels, const std::string& indent) {
  std::string out;
  char buf[64];
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    out += indent;
    if (row_labels) {
      std::snprintf(buf, sizeof buf, "%-3s", row_labels[r]);
      out += buf;
    }
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      std::snprintf(buf, sizeof buf, " %11.6f", m(r, c));
      out += buf;
    }
    out += "\n";
  }
  return out;
}

}  // namespace

nlohmann::json model_json(const std::string& configuration, const problems::freeflyer::RigidAssembly& a) {
  nlohmann::json j = problems::freeflyer::assembly_json(a);
  j["configuration"] = configuration;
  return j;
}

std::string model_text(const std::string& configuration, const problems::freeflyer::RigidAssembly& a) {
  static const char* const kWrench[] = {"Fx", "Fy", "Fz", "Mx", "My", "Mz"};
  std::ostringstream os;
  os.precision(7);
  os << "configuration: " << configuration << "\n";
  os << "mass [kg]: " << a.mass << "\n";
  os << "CoM [m] (assembly frame): " << a.com.transpose() << "\n";
  os << "inertia about the CoM [kg m^2]:\n" << format_matrix(a.inertia, nullptr, "  ");
  if (!a.vehicles.empty()) {
    os << "lambda_rpm [N/rpm^2]: " << a.vehicles.front().design.lambda_rpm << "\n";
    os << "K2/K1 [m]: " << a.vehicles.front().design.k2_over_k1 << "\n";
  }
  for (const auto& b : a.bodies) {
    os << "body " << b.name << ": mass " << b.mass << " kg, CoM offset from composite CoM " << b.position.transpose()
       << " m\n";
  }
  for (const auto& v : a.vehicles) {
    os << "vehicle " << v.name << ": offset c_off " << v.offset.transpose() << " m; actuation A_N (columns rotors 1.."
       << v.actuation.cols() << "):\n"
       << format_matrix(v.actuation, kWrench, "  ");
  }
  return os.str();
}

nlohmann::json scenario_model_json(const problems::Scenario& s) {
  const core::Model& m = *s.model.model;
  nlohmann::json j;
  j["scenario"] = s.name;
  j["family"] = s.model_family;
  j["nx"] = m.nx();
  j["nu"] = m.nu();
  j["np"] = m.np();
  j["state_groups"] = nlohmann::json::array();
  for (const core::StateGroup& g : m.state_groups()) {
    const char* kind = g.kind == core::GroupKind::quaternion ? "quaternion"
                       : g.kind == core::GroupKind::angle    ? "angle"
                                                             : "vector";
    j["state_groups"].push_back({{"name", g.name}, {"offset", g.offset}, {"size", g.size}, {"kind", kind}});
  }
  j["state_names"] = m.state_names();
  j["input_names"] = m.input_names();
  j["clearance_radius"] = s.model.clearance_radius;
  j["properties"] = s.model.properties;
  return j;
}

std::string scenario_model_text(const nlohmann::json& j) {
  std::ostringstream os;
  os << "scenario: " << j["scenario"].get<std::string>() << "\nmodel family: " << j["family"].get<std::string>()
     << "\nnx " << j["nx"] << ", nu " << j["nu"] << ", np " << j["np"] << "\nstate groups:";
  for (const auto& g : j["state_groups"]) {
    os << " " << g["name"].get<std::string>() << "[" << g["offset"] << ".." << g["offset"].get<int>() + g["size"].get<int>() - 1
       << "]" << (g["kind"] == "vector" ? "" : " (" + g["kind"].get<std::string>() + ")");
  }
  os << "\nclearance radius [m]: " << j["clearance_radius"] << "\n";
  if (j["family"] == "freeflyer") {
    // The assembly (named or model.assembly) derived as `ocplab model <configuration>` prints it.
    const nlohmann::json& p = j["properties"];
    const std::string label = p["configuration"].get<std::string>() + (p.contains("assembly") ? " (model.assembly)" : "");
    os << model_text(label, problems::freeflyer::assembly_of(p));
  } else {
    os << "properties:\n" << j["properties"].dump(2) << "\n";
  }
  return os.str();
}

ModelDescription describe_model(const std::string& configuration) {
  const auto names = problems::freeflyer::configuration_names();
  if (std::find(names.begin(), names.end(), configuration) != names.end()) {
    const auto assembly = problems::freeflyer::configuration_by_name(configuration);
    return {model_json(configuration, assembly), model_text(configuration, assembly)};
  }
  std::string path;
  try {
    path = problems::resolve_scenario(configuration);
  } catch (const core::ValidationError& e) {
    throw core::ValidationError("configuration", "unknown configuration '" + configuration +
                                                     "' (expected single, payload, formation or a scenario; " +
                                                     e.what() + ")");
  }
  const problems::Scenario s = problems::load_scenario(path);
  nlohmann::json j = scenario_model_json(s);
  std::string text = scenario_model_text(j);
  return {std::move(j), std::move(text)};
}

}  // namespace ocplab::apps
