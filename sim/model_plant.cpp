#include "sim/model_plant.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/manifold.hpp"
#include "core/validation.hpp"

namespace ocplab::sim {

bool ModelPlantOptions::is_valid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return false;
  };
  std::string cvode_error;
  if (!cvode.is_valid(&cvode_error)) return fail("cvode." + cvode_error);
  if (input_lower.size() != input_upper.size()) return fail("input_upper: expected as many entries as input_lower");
  for (Eigen::Index i = 0; i < input_lower.size(); ++i) {
    if (std::isnan(input_lower[i]) || std::isnan(input_upper[i]) || input_lower[i] > input_upper[i]) {
      return fail("input_lower[" + std::to_string(i) + "]: lower bound above upper bound or NaN");
    }
  }
  return true;
}

ModelPlant::ModelPlant(std::shared_ptr<const core::Model> model, std::vector<double> parameters,
                       const Eigen::VectorXd& x0, const ModelPlantOptions& options)
    : model_(model ? std::move(model) : throw core::ValidationError("model", "no model")),
      parameters_(std::move(parameters)),
      options_(options),
      quaternions_(model_->quaternion_offsets()),
      x_(x0),
      command_(Eigen::VectorXd::Zero(model_->nu())),
      bias_(Eigen::VectorXd::Zero(model_->nu())),
      u_(Eigen::VectorXd::Zero(model_->nu())),
      ode_(*model_, std::span<const double>(u_.data(), static_cast<std::size_t>(u_.size())), parameters_),
      cvode_((core::require_valid("plant", options_), ode_), options_.cvode) {
  const int nx = model_->nx(), nu = model_->nu();
  if (static_cast<int>(parameters_.size()) != model_->np()) {
    throw core::ValidationError("parameters", "expected " + std::to_string(model_->np()) + " values (got " +
                                                  std::to_string(parameters_.size()) + ")");
  }
  model_->validate_parameters(parameters_);
  if (x_.size() != nx) {
    throw core::ValidationError("x0", "expected " + std::to_string(nx) + " values (got " + std::to_string(x_.size()) + ")");
  }
  for (int i = 0; i < nx; ++i) core::require_finite("x0[" + std::to_string(i) + "]", x_[i]);
  if (options_.input_lower.size() != 0 && options_.input_lower.size() != nu) {
    throw core::ValidationError("plant.input_lower", "expected " + std::to_string(nu) + " values (got " +
                                                         std::to_string(options_.input_lower.size()) + ")");
  }
  core::normalize_quaternions(x_, quaternions_);
  saved_ = x_;
  refresh_input();
}

void ModelPlant::check_point(const std::string& name, const char* field) const {
  if (name != kPoint) {
    throw core::ValidationError(field, "the plant of model " + model_->name() + " has only '" + kPoint + "' (got '" +
                                           name + "')");
  }
}

Eigen::VectorXd ModelPlant::measure(const std::string& point, bool /*whole*/) const {
  check_point(point, "point");
  return x_;
}

int ModelPlant::actuator_inputs(const std::string& actuator) const {
  check_point(actuator, "actuator");
  return model_->nu();
}

void ModelPlant::apply(const std::string& actuator, std::span<const double> u) {
  check_point(actuator, "actuator");
  if (static_cast<int>(u.size()) != model_->nu()) {
    throw core::ValidationError("commands", "expected " + std::to_string(model_->nu()) + " inputs (got " +
                                                std::to_string(u.size()) + ")");
  }
  for (std::size_t i = 0; i < u.size(); ++i) core::require_finite("commands[" + std::to_string(i) + "]", u[i]);
  command_ = Eigen::Map<const Eigen::VectorXd>(u.data(), static_cast<Eigen::Index>(u.size()));
  refresh_input();
}

void ModelPlant::set_input_bias(const Eigen::VectorXd& bias) {
  if (bias.size() != model_->nu()) {
    throw core::ValidationError("input_bias", "expected " + std::to_string(model_->nu()) + " values (got " +
                                                  std::to_string(bias.size()) + ")");
  }
  core::require_finite("input_bias", bias);
  bias_ = bias;
  refresh_input();
}

void ModelPlant::refresh_input() {
  Eigen::VectorXd u = command_ + bias_;
  if (options_.input_lower.size() == u.size()) u = u.cwiseMax(options_.input_lower).cwiseMin(options_.input_upper);
  if (u == u_ && !needs_reset_) return;
  u_ = u;
  ode_.set_input(std::span<const double>(u_.data(), static_cast<std::size_t>(u_.size())));
  needs_reset_ = true;  // the right-hand side jumps: a fresh BDF history
}

void ModelPlant::restart() {
  cvode_.reset(time_, std::span<const double>(x_.data(), static_cast<std::size_t>(x_.size())));
  counted_ = {};
  needs_reset_ = false;
  ++counters_.restarts;
}

core::Status ModelPlant::advance(double dt, bool renormalize, double hold) {
  if (!std::isfinite(dt) || dt < 0.0) {
    throw core::ValidationError("dt", "must be finite and non-negative (got " + core::format_number(dt) + ")");
  }
  if (dt == 0.0) return core::Status::Success();
  ++counters_.advances;
  saved_ = x_;
  if (needs_reset_) restart();
  integrators::CvodeResult r =
      cvode_.advance(time_ + dt, std::span<double>(x_.data(), static_cast<std::size_t>(x_.size())), time_ + hold);
  counters_.add(cvode_.stats(), counted_);
  if (r.status.ok() && !x_.allFinite()) {
    r.status = {core::StatusCode::nan_detected, core::NanOrigin::model, 0, "the plant state became non-finite"};
  }
  if (!r.status.ok()) {
    ++counters_.failures;
    x_ = saved_;
    needs_reset_ = true;
    r.status.message = "plant of model " + model_->name() + ": " + r.status.message;
    return r.status;
  }
  time_ += dt;
  if (!renormalize) return r.status;
  for (int q : quaternions_) {
    const double n = x_.segment<4>(q).norm();
    if (std::abs(n - 1.0) > 1e-12) {
      x_.segment<4>(q) /= n;
      needs_reset_ = true;
    }
  }
  return r.status;
}

}  // namespace ocplab::sim
