// Model family "cartpole": a pole on a cart, the swing-up benchmark of trajectory
// optimization.  Reference: M. Kelly, "An Introduction to Trajectory Optimization: How
// to Do Your Own Direct Collocation", SIAM Review 59(4):849-904, 2017, Sec. 6 and
// App. E (cart-pole swing-up: move the cart by d and swing the pole from hanging down
// to upright in T seconds with a bounded force, minimizing the integral of u^2).
//
//   model:
//     family: cartpole
//     cart_mass: 1.0    # m1 [kg], > 0 (default 1.0)
//     pole_mass: 0.3    # m2 [kg], > 0, a point mass at the end of a massless pole (default 0.3)
//     length: 0.5       # l [m], > 0, pivot to the pole's mass (default 0.5)
//     gravity: 9.81     # g [m/s^2], >= 0 (default 9.81)
//
// State x = [p, theta, v, omega]: cart position [m] along the rail, pole angle [rad] from
// hanging straight down (counter-clockwise, theta = pi upright), cart velocity [m/s],
// pole rate [rad/s].  Input u [N]: horizontal force on the cart.
//
// Dynamics, from the Lagrangian of the cart (m1 at p) and the pole mass (m2 at
// (p + l sin theta, -l cos theta)) without friction:
//   v'     = (u + m2 l sin(theta) omega^2 + m2 g sin(theta) cos(theta)) / (m1 + m2 sin^2(theta))
//   omega' = -(cos(theta) v' + g sin(theta)) / l
//
// theta is a plain vector group, not an angle: the swing-up goal is theta = pi, and
// wrapping errors at +-pi would put a discontinuity of the tracking cost right at the start.
// Parameter layout p = [m1, m2, l, g].
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/validation.hpp"
#include "problems/model_family.hpp"

namespace ocplab::problems {
namespace cartpole {
namespace {

class CartPoleModel : public core::ModelBase<CartPoleModel> {
 public:
  static constexpr int kCartMass = 0;
  static constexpr int kPoleMass = 1;
  static constexpr int kLength = 2;
  static constexpr int kGravity = 3;

  [[nodiscard]] std::string name() const override { return "cartpole"; }
  [[nodiscard]] int nx() const override { return 4; }
  [[nodiscard]] int nu() const override { return 1; }
  [[nodiscard]] int np() const override { return 4; }
  [[nodiscard]] std::vector<core::StateGroup> state_groups() const override {
    using core::GroupKind;
    return {{"p", 0, 1, GroupKind::vector},
            {"theta", 1, 1, GroupKind::vector},
            {"v", 2, 1, GroupKind::vector},
            {"omega", 3, 1, GroupKind::vector}};
  }
  [[nodiscard]] std::vector<std::string> state_names() const override { return {"p", "theta", "v", "omega"}; }
  [[nodiscard]] std::vector<std::string> input_names() const override { return {"force"}; }

  void validate_parameters(std::span<const double> p) const override {
    Model::validate_parameters(p);
    core::require_positive("parameters.cart_mass", p[kCartMass]);
    core::require_positive("parameters.pole_mass", p[kPoleMass]);
    core::require_positive("parameters.length", p[kLength]);
    core::require_nonnegative("parameters.gravity", p[kGravity]);
  }

  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> p, std::span<T> xdot) const {
    using std::cos;
    using std::sin;
    const double m1 = p[kCartMass], m2 = p[kPoleMass], l = p[kLength], g = p[kGravity];
    const T s = sin(x[1]);
    const T c = cos(x[1]);
    const T cart_acc = (u[0] + m2 * l * s * x[3] * x[3] + m2 * g * s * c) / (m1 + m2 * s * s);
    xdot[0] = x[2];
    xdot[1] = x[3];
    xdot[2] = cart_acc;
    xdot[3] = -(c * cart_acc + g * s) * (1.0 / l);
  }
};

class CartPoleFamily : public ModelFamily {
 public:
  std::string name() const override { return "cartpole"; }
  std::string description() const override {
    return "pole on a cart (p, theta, v, omega; horizontal force; Kelly 2017 swing-up)";
  }

  ModelSetup build(const io::YamlReader& section) const override {
    const auto positive = [](double v) { return v > 0.0; };
    const double m1 = read_family_scalar(section, "cart_mass", 1.0, positive, "must be positive");
    const double m2 = read_family_scalar(section, "pole_mass", 0.3, positive, "must be positive");
    const double l = read_family_scalar(section, "length", 0.5, positive, "must be positive");
    const double g = read_family_scalar(
        section, "gravity", 9.81, [](double v) { return v >= 0.0; }, "must be non-negative");
    section.reject_unknown_keys();
    ModelSetup setup;
    setup.model = std::make_shared<CartPoleModel>();
    setup.parameters = {m1, m2, l, g};
    setup.model->validate_parameters(setup.parameters);
    setup.clearance_radius = 0.0;
    setup.properties = {{"cart_mass", m1}, {"pole_mass", m2}, {"length", l}, {"gravity", g}};
    return setup;
  }

  std::string input_unit() const override { return "N"; }
};

}  // namespace
}  // namespace cartpole

void register_model_family_cartpole() { register_model_family(std::make_shared<cartpole::CartPoleFamily>()); }

}  // namespace ocplab::problems
