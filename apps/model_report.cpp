#include "apps/model_report.hpp"

#include <cstdio>
#include <sstream>

namespace ocplab::apps {
namespace {

nlohmann::json rows(const Eigen::MatrixXd& m) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    out.push_back(row);
  }
  return out;
}

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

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
  nlohmann::json j;
  j["configuration"] = configuration;
  j["mass"] = a.mass;
  j["com"] = vec(a.com);
  j["inertia"] = rows(a.inertia);
  j["lambda_rpm"] = a.vehicles.empty() ? 0.0 : a.vehicles.front().design.lambda_rpm;
  j["k2_over_k1"] = a.vehicles.empty() ? 0.0 : a.vehicles.front().design.k2_over_k1;
  j["vehicles"] = nlohmann::json::array();
  for (const auto& v : a.vehicles) {
    j["vehicles"].push_back({{"name", v.name},
                             {"offset", vec(v.offset)},
                             {"lambda_rpm", v.design.lambda_rpm},
                             {"actuation", rows(v.actuation)}});
  }
  j["bodies"] = nlohmann::json::array();
  for (const auto& b : a.bodies) {
    j["bodies"].push_back({{"name", b.name}, {"mass", b.mass}, {"position", vec(b.position)}});
  }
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

}  // namespace ocplab::apps
