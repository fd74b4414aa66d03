#pragma once
// Free final time by time scaling (issue 18, minimum time): the model's state gains the
// duration T as a last component with zero dynamics, and the dynamics are scaled by
// T / T0 on the OCP's nominal grid of N intervals of T0 / N.  T is then one decision
// variable per problem (the intervals are equal, dt = T / N) that every transcription
// with a free initial state component carries: the OCP leaves x_0's T free in
// [T_min, T_max] (Ocp::set_initial_state_free) and FreeTimeCost adds weight * T.
#include <array>
#include <memory>
#include <optional>

#include "core/function.hpp"
#include "core/model.hpp"
#include "core/ocp.hpp"

namespace ocplab::core {

/// x' = [x; T], u' = u:  d/dtau x = (T / T0) f(x, u),  d/dtau T = 0, with tau the
/// nominal time (0 .. T0).  Groups: the inner model's, then "T" (a vector of size 1).
class TimeScaledModel : public ModelBase<TimeScaledModel> {
 public:
  TimeScaledModel(std::shared_ptr<const Model> inner, double nominal_duration);

  [[nodiscard]] std::string name() const override { return inner_->name() + "+free_time"; }
  [[nodiscard]] int nx() const override { return nx_ + 1; }
  [[nodiscard]] int nu() const override { return inner_->nu(); }
  [[nodiscard]] int np() const override { return inner_->np(); }
  [[nodiscard]] std::vector<StateGroup> state_groups() const override;
  [[nodiscard]] std::vector<std::string> state_names() const override;
  [[nodiscard]] std::vector<std::string> input_names() const override { return inner_->input_names(); }
  void validate_parameters(std::span<const double> p) const override { inner_->validate_parameters(p); }

  [[nodiscard]] const Model& inner() const { return *inner_; }
  [[nodiscard]] double nominal_duration() const { return t0_; }
  /// The index of T in the state.
  [[nodiscard]] int duration_index() const { return nx_; }

  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> p, std::span<T> xdot) const {
    std::array<T, kMaxDimension> f;
    inner_->compute(x.first(static_cast<std::size_t>(nx_)), u, p, std::span<T>(f.data(), static_cast<std::size_t>(nx_)));
    const T scale = x[static_cast<std::size_t>(nx_)] * (1.0 / t0_);
    for (int i = 0; i < nx_; ++i) xdot[static_cast<std::size_t>(i)] = scale * f[static_cast<std::size_t>(i)];
    xdot[static_cast<std::size_t>(nx_)] = T(0.0);
  }

 private:
  std::shared_ptr<const Model> inner_;
  int nx_;
  double t0_;
};

/// The terminal residual r = sqrt(T) of a TimeScaledModel's duration, so that the
/// cost term weight r^2 is weight * T (T > 0 is kept by its bounds).
class FreeTimeResidual : public FunctionBase<FreeTimeResidual> {
 public:
  FreeTimeResidual(int nx, int nu, int duration_index) : nx_(nx), nu_(nu), index_(duration_index) {}
  [[nodiscard]] int nx() const override { return nx_; }
  [[nodiscard]] int nu() const override { return nu_; }
  [[nodiscard]] int size() const override { return 1; }
  template <class T>
  void eval(std::span<const T> x, std::span<const T> /*u*/, std::span<const double> /*data*/, std::span<T> r) const {
    using std::sqrt;
    using ad::sqrt;
    r[0] = sqrt(x[static_cast<std::size_t>(index_)]);
  }

 private:
  int nx_, nu_, index_;
};

/// Makes `ocp` (built on a TimeScaledModel) a free-time problem: x_0's T free in
/// [t_min, t_max] starting from the initial state's T, and the terminal cost weight * T
/// (term "free_time").  Throws ValidationError("horizon.free_time...") on bad limits.
void make_free_time(Ocp& ocp, double t_min, double t_max, double weight);

/// The duration T of a free-time OCP's trajectory (x_0's T), or nullopt when the OCP's
/// model is not time scaled.
std::optional<double> free_duration(const Ocp& ocp, const Trajectory& trajectory);
/// Puts a free-time trajectory on its physical grid, t_k = k T / N (nothing otherwise).
void to_physical_time(const Ocp& ocp, Trajectory& trajectory);

}  // namespace ocplab::core
