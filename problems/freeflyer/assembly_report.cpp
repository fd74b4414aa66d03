#include "problems/freeflyer/assembly_report.hpp"

namespace ocplab::problems::freeflyer {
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

}  // namespace

nlohmann::json assembly_json(const RigidAssembly& a) {
  nlohmann::json j;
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

}  // namespace ocplab::problems::freeflyer
