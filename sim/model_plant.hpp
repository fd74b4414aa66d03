#pragma once
// The generic plant: a model family's own dynamics xdot = f(x, u; p) integrated by
// CVODE (BDF with the model's AD Jacobian), so that any family that can be planned
// can also be flown.  It is exact for the prediction model (no unmodelled physics
// beyond what the closed loop injects: measurement noise, delay, faults, and the
// input disturbance below), which is what a new family needs first; a family with
// a richer simulator of its own (the free-flyer's rigid clusters) brings that.
//
// One measured point and one actuator, both named "system".  Inputs are clamped to
// [input_lower, input_upper] (the actuator's limits) and a constant input bias
// (an unmodelled actuator offset, model units) is added before clamping.  Unit
// quaternion slices are renormalized after every advance (then CVODE restarts).
#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "integrators/cvode.hpp"
#include "integrators/model_ode.hpp"
#include "sim/system.hpp"

namespace ocplab::sim {

struct ModelPlantOptions {
  integrators::CvodeOptions cvode{};
  /// Actuator limits (nu each, +-inf = none); empty = unlimited.
  Eigen::VectorXd input_lower, input_upper;
  bool is_valid(std::string* error) const;
};

class ModelPlant final : public System {
 public:
  static constexpr const char* kPoint = "system";

  /// Starts at x0 (nx, finite, quaternions normalized) with zero input.  Throws
  /// core::ValidationError naming the field ("x0[i]", "parameters", "input_lower", ...).
  ModelPlant(std::shared_ptr<const core::Model> model, std::vector<double> parameters, const Eigen::VectorXd& x0,
             const ModelPlantOptions& options = {});

  [[nodiscard]] double time() const override { return time_; }
  core::Status advance(double dt) override { return advance(dt, true); }
  /// System::advance_to_output: no renormalization, so no restart at the output point.
  core::Status advance_to_output(double dt, double hold) override { return advance(dt, false, hold); }
  [[nodiscard]] std::vector<std::string> points() const override { return {kPoint}; }
  [[nodiscard]] Eigen::VectorXd measure(const std::string& point, bool whole) const override;
  [[nodiscard]] std::vector<std::string> actuators() const override { return {kPoint}; }
  [[nodiscard]] int actuator_inputs(const std::string& actuator) const override;
  void apply(const std::string& actuator, std::span<const double> u) override;
  [[nodiscard]] PlantCounters counters() const override { return counters_; }

  /// A constant bias added to every command (nu, model units; zero by default).
  void set_input_bias(const Eigen::VectorXd& bias);
  [[nodiscard]] const Eigen::VectorXd& state() const { return x_; }
  /// The input the plant applies now (command + bias, clamped).
  [[nodiscard]] const Eigen::VectorXd& input() const { return u_; }
  [[nodiscard]] const core::Model& model() const { return *model_; }

 private:
  /// Integrates by dt; renormalize: the quaternions after it (then CVODE restarts).
  /// hold > dt: CVODE may step up to hold past now (the input is held; an output point).
  core::Status advance(double dt, bool renormalize, double hold = 0.0);
  void check_point(const std::string& name, const char* field) const;
  void refresh_input();
  void restart();

  std::shared_ptr<const core::Model> model_;
  std::vector<double> parameters_;
  ModelPlantOptions options_;
  std::vector<int> quaternions_;
  Eigen::VectorXd x_, saved_, command_, bias_, u_;
  integrators::ModelOdeSystem ode_;
  integrators::Cvode cvode_;
  integrators::CvodeStats counted_{};
  bool needs_reset_ = true;
  double time_ = 0.0;
  PlantCounters counters_{};
};

}  // namespace ocplab::sim
