// The code of docs/extending.md, compiled and linked by test_backends so that the guide
// cannot drift from what builds: ExtendingGuide.EveryCodeBlockIsInTheCompiledExample checks
// that every ```cpp block of the guide appears here line for line, and the ExtendingGuide tests
// call it as the generated family list and a planner would.
#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/costs.hpp"
#include "core/dual.hpp"
#include "core/model.hpp"
#include "core/ocp.hpp"
#include "core/validation.hpp"
#include "problems/model_family.hpp"

class Cart : public ocplab::core::ModelBase<Cart> {
 public:
  std::string name() const override { return "cart"; }
  int nx() const override { return 2; }   // [position, velocity]
  int nu() const override { return 1; }   // force [N]
  int np() const override { return 2; }   // [mass, damping]
  std::vector<ocplab::core::StateGroup> state_groups() const override {
    return {{"p", 0, 1, ocplab::core::GroupKind::vector}, {"v", 1, 1, ocplab::core::GroupKind::vector}};
  }
  void validate_parameters(std::span<const double> p) const override {
    Model::validate_parameters(p);  // size and finiteness
    ocplab::core::require_positive("parameters.mass", p[0]);
  }
  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> p, std::span<T> xdot) const {
    xdot[0] = x[1];
    xdot[1] = (u[0] - p[1] * x[1]) / p[0];
  }
};

namespace ocplab::problems {
class CartFamily : public ocplab::problems::ModelFamily {
 public:
  std::string name() const override { return "cart"; }
  std::string description() const override { return "a damped cart on a rail"; }
  ocplab::problems::ModelSetup build(const ocplab::problems::io::YamlReader& section) const override {
    const double mass = section.get_double("mass", 1.0);
    if (!(mass > 0.0)) section["mass"].fail("must be positive");
    ocplab::problems::ModelSetup s;
    s.model = std::make_shared<Cart>();
    s.parameters = {mass, section.get_double("damping", 0.0)};
    s.clearance_radius = 0.0;
    return s;
  }
};
void register_model_family_cart() { register_model_family(std::make_shared<CartFamily>()); }
}  // namespace ocplab::problems

/// r = speed - v_ref (one component): track a scalar speed on a 3-D velocity group.
class SpeedResidual : public ocplab::core::FunctionBase<SpeedResidual> {
 public:
  SpeedResidual(int nx, int nu, int v_offset, double v_ref) : nx_(nx), nu_(nu), o_(v_offset), v_ref_(v_ref) {}
  int nx() const override { return nx_; }
  int nu() const override { return nu_; }
  int size() const override { return 1; }
  template <class T>
  void eval(std::span<const T> x, std::span<const T>, std::span<const double>, std::span<T> r) const {
    using std::sqrt;
    using ocplab::ad::sqrt;
    r[0] = sqrt(x[o_] * x[o_] + x[o_ + 1] * x[o_ + 1] + x[o_ + 2] * x[o_ + 2] + 1e-12) - v_ref_;
  }
 private:
  int nx_, nu_, o_;
  double v_ref_;
};

/// |v_xy|^2 <= v_max^2 as g = vx^2 + vy^2 - v_max^2 <= 0.
class PlanarSpeedLimit : public ocplab::core::FunctionBase<PlanarSpeedLimit> {
 public:
  PlanarSpeedLimit(int nx, int nu, double v_max) : nx_(nx), nu_(nu), v2_(v_max * v_max) {}
  int nx() const override { return nx_; }
  int nu() const override { return nu_; }
  int size() const override { return 1; }
  template <class T>
  void eval(std::span<const T> x, std::span<const T>, std::span<const double>, std::span<T> g) const {
    g[0] = x[3] * x[3] + x[4] * x[4] - v2_;
  }
 private:
  int nx_, nu_;
  double v2_;
};

namespace ocplab::testing {

/// The guide's cost term and constraint added to `ocp` (a free-flyer OCP: nx 13, nu 6).
void add_extending_guide_terms(ocplab::core::Ocp& ocp) {
  ocp.add_stage_cost({"speed", std::make_shared<SpeedResidual>(13, 6, 3, 0.2), Eigen::VectorXd::Constant(1, 5.0)});
  ocp.add_path_constraint({"speed_limit", std::make_shared<PlanarSpeedLimit>(13, 6, 0.3), {}});
}

}  // namespace ocplab::testing
