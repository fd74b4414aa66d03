#include "apps/qp_output.hpp"

#include "backends/qp/qp_json.hpp"

#include <cmath>
#include <cstdio>
#include <string_view>
#include <vector>

#include "core/status.hpp"

namespace ocplab::apps {
namespace {

using nlohmann::json;

using qp::number_json;
using qp::vector_json;

json stages_json(const std::vector<Eigen::VectorXd>& per_stage) {
  json a = json::array();
  for (const auto& v : per_stage) a.push_back(vector_json(v));
  return a;
}

std::string format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

}  // namespace

std::string qp_replay_text(const QpReplay& r) {
  const qp::QpStats& s = r.stats;
  std::string line = r.solver + ": " + std::string(core::to_string(s.status));
  if (s.message != nullptr && *s.message != '\0') line += std::string(" (") + s.message + ")";
  line += ", " + std::to_string(s.iterations) + " iterations";
  line += ", objective " + format("%.12e", s.objective);
  line += ", kkt stationarity " + format("%.2e", s.kkt.stationarity);
  line += " equality " + format("%.2e", s.kkt.equality);
  line += " inequality " + format("%.2e", s.kkt.inequality);
  line += " complementarity " + format("%.2e", s.kkt.complementarity);
  line += ", u0 [";
  if (!r.solution.u.empty()) {
    const Eigen::VectorXd& u0 = r.solution.u.front();
    for (Eigen::Index i = 0; i < u0.size(); ++i) line += (i > 0 ? ", " : "") + format("%.9g", u0[i]);
  }
  line += "]";
  return line;
}

json qp_replay_json(const QpReplay& r) {
  const qp::QpStats& s = r.stats;
  json j;
  j["solver"] = r.solver;
  j["status"] = std::string(core::to_string(s.status));
  j["message"] = s.message != nullptr ? s.message : "";
  j["iterations"] = s.iterations;
  j["objective"] = number_json(s.objective);
  j["kkt"] = {{"stationarity", number_json(s.kkt.stationarity)},
              {"equality", number_json(s.kkt.equality)},
              {"inequality", number_json(s.kkt.inequality)},
              {"complementarity", number_json(s.kkt.complementarity)}};
  j["u0"] = r.solution.u.empty() ? json::array() : vector_json(r.solution.u.front());
  j["solve_time_s"] = r.solve_time_s;
  return j;
}

json qp_solution_json(const QpReplay& r) {
  json j = qp_replay_json(r);
  const qp::OcpQpSolution& sol = r.solution;
  j["horizon"] = static_cast<int>(sol.x.size()) - 1;
  j["x"] = stages_json(sol.x);
  j["u"] = stages_json(sol.u);
  j["pi"] = stages_json(sol.pi);
  j["lam_lbx"] = stages_json(sol.lam_lbx);
  j["lam_ubx"] = stages_json(sol.lam_ubx);
  j["lam_lbu"] = stages_json(sol.lam_lbu);
  j["lam_ubu"] = stages_json(sol.lam_ubu);
  j["lam_lg"] = stages_json(sol.lam_lg);
  j["lam_ug"] = stages_json(sol.lam_ug);
  // Slacks of the soft rows (empty per stage without them) and their multipliers.
  j["sl"] = stages_json(sol.sl);
  j["su"] = stages_json(sol.su);
  j["lam_sl"] = stages_json(sol.lam_sl);
  j["lam_su"] = stages_json(sol.lam_su);
  return j;
}

}  // namespace ocplab::apps
