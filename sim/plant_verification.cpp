#include "sim/plant_verification.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <stdexcept>

#include "core/validation.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"
#include "problems/freeflyer/rotor_aero.hpp"
#include "sim/plant.hpp"

namespace ocplab::sim {

namespace fr = problems::freeflyer;

std::vector<std::vector<double>> default_verification_inputs(int num_inputs) {
  if (num_inputs < 1) throw core::ValidationError("num_inputs", "must be positive (got " + std::to_string(num_inputs) + ")");
  const auto n = static_cast<std::size_t>(num_inputs);
  std::vector<std::vector<double>> cases;
  for (const double s : {5000.0, -5000.0}) {
    for (std::size_t i = 0; i < n; ++i) {
      std::vector<double> u(n, 0.0);
      u[i] = s;
      cases.push_back(std::move(u));
    }
  }
  cases.emplace_back(n, 5000.0);
  cases.emplace_back(n, -5000.0);
  std::vector<double> alternating(n), ramp(n), signed_ramp(n), halves(n);
  for (std::size_t i = 0; i < n; ++i) {
    alternating[i] = i % 2 == 0 ? 5000.0 : -5000.0;
    ramp[i] = 1000.0 * static_cast<double>(i % 6 + 1);
    signed_ramp[i] = (i % 3 == 0 ? -1.0 : 1.0) * (3000.0 + 500.0 * static_cast<double>(i % 6));
    halves[i] = 2 * i < n ? 8000.0 : -4000.0;
  }
  cases.push_back(std::move(alternating));
  cases.push_back(std::move(ramp));
  cases.push_back(std::move(signed_ramp));
  cases.push_back(std::move(halves));
  return cases;
}

std::vector<AccelerationCheck> verify_plant(const fr::RigidAssembly& assembly, const VerifyOptions& options) {
  core::require_finite("velocity", options.velocity);
  core::require_finite("angular_velocity", options.angular_velocity);
  core::require_unit_quaternion("attitude", options.attitude);
  const int nu = assembly.num_inputs();
  if (nu < 1) throw core::ValidationError("assembly", "has no rotors to verify");
  const std::vector<std::vector<double>> inputs =
      options.inputs.empty() ? default_verification_inputs(nu) : options.inputs;
  for (std::size_t c = 0; c < inputs.size(); ++c) {
    const std::string field = "inputs[" + std::to_string(c) + "]";
    if (static_cast<int>(inputs[c].size()) != nu) {
      throw core::ValidationError(field, "expected " + std::to_string(nu) + " rotor speeds (got " +
                                             std::to_string(inputs[c].size()) + ")");
    }
    for (std::size_t j = 0; j < inputs[c].size(); ++j) {
      core::require_finite(field + "[" + std::to_string(j) + "]", inputs[c][j]);
    }
  }

  State13 x;
  x << Eigen::Vector3d::Zero(), options.velocity, options.attitude.normalized(), options.angular_velocity;

  const fr::FreeFlyerModel model = fr::FreeFlyerModel::for_assembly(assembly);
  const std::vector<double> p = model.parameters(assembly);

  std::vector<fr::RotorAero> aero;
  for (const fr::VehicleMount& m : assembly.vehicles) {
    fr::RotorAero a = fr::rotor_aero_for(m.design);
    a.drag = options.drag;
    a.motor_lag = false;
    aero.push_back(a);
  }
  Plant plant = Plant::from_assembly(assembly, x, aero);
  const std::string probe = plant.body_names().front();

  std::vector<AccelerationCheck> checks;
  Eigen::VectorXd u(nu);
  Eigen::VectorXd xdot(fr::FreeFlyerModel::kNx);
  for (const std::vector<double>& rpm : inputs) {
    plant.set_commands(rpm);
    const ClusterAcceleration acc = plant.acceleration(probe);
    for (const fr::VehicleMount& m : assembly.vehicles) {
      for (Eigen::Index i = 0; i < m.actuation.cols(); ++i) {
        const auto j = static_cast<std::size_t>(m.first_input + i);
        u[m.first_input + i] = fr::rpm_to_force(rpm[j], m.design.lambda_rpm);
      }
    }
    model.evaluate(x, u, p, xdot);
    AccelerationCheck check;
    check.rpm = rpm;
    check.linear_plant = acc.linear;
    check.angular_plant = acc.angular;
    check.linear_model = xdot.segment<3>(3);
    check.angular_model = xdot.segment<3>(10);
    checks.push_back(std::move(check));
  }
  return checks;
}

double max_linear_difference(const std::vector<AccelerationCheck>& checks) {
  double m = 0.0;
  for (const AccelerationCheck& c : checks) m = std::max(m, c.linear_difference().cwiseAbs().maxCoeff());
  return m;
}

double max_angular_difference(const std::vector<AccelerationCheck>& checks) {
  double m = 0.0;
  for (const AccelerationCheck& c : checks) m = std::max(m, c.angular_difference().cwiseAbs().maxCoeff());
  return m;
}

namespace {
void put(std::ostream& out, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  out << ',' << buf;
}
void put3(std::ostream& out, const Eigen::Vector3d& v) {
  for (int k = 0; k < 3; ++k) put(out, v[k]);
}
}  // namespace

void write_csv(std::ostream& out, const std::vector<AccelerationCheck>& checks) {
  const std::size_t n = checks.empty() ? 0 : checks.front().rpm.size();
  out << "case";
  for (std::size_t j = 0; j < n; ++j) out << ",rpm_" << j + 1;
  for (const char* group : {"linear", "angular"}) {
    for (const char* side : {"plant", "model", "diff"}) {
      for (const char* axis : {"x", "y", "z"}) out << ',' << group << '_' << side << '_' << axis;
    }
  }
  out << '\n';
  for (std::size_t c = 0; c < checks.size(); ++c) {
    const AccelerationCheck& k = checks[c];
    out << c;
    for (const double r : k.rpm) put(out, r);
    put3(out, k.linear_plant);
    put3(out, k.linear_model);
    put3(out, k.linear_difference());
    put3(out, k.angular_plant);
    put3(out, k.angular_model);
    put3(out, k.angular_difference());
    out << '\n';
  }
}

void write_csv(const std::string& path, const std::vector<AccelerationCheck>& checks) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream file(tmp, std::ios::trunc);
    if (!file) throw std::runtime_error("cannot write '" + path + "': cannot open '" + tmp + "'");
    write_csv(file, checks);
    file.close();
    if (!file) {
      std::filesystem::remove(tmp);
      throw std::runtime_error("cannot write '" + path + "': write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw std::runtime_error("cannot write '" + path + "': " + ec.message());
  }
}

}  // namespace ocplab::sim
