// Model family "chain": the hanging chain of point masses connected by springs, one end
// fixed, the other moved by its velocity, the NMPC benchmark of ACADO and acados.
// Reference: L. Wirsching, H. G. Bock, M. Diehl, "Fast NMPC of a chain of mass points
// connected by springs", Proc. IEEE CCA 2006, Sec. II (model and default parameters).
//
//   model:
//     family: chain
//     masses: 3           # M free masses, 1..9 (nx = 6 M + 3; ipopt: exact Hessians for M <= 3,
//                         # limited-memory above, as for any nx + nu > 28)
//     mass: 0.033         # of each free mass [kg], > 0
//     stiffness: 1.0      # D [N/m], > 0
//     rest_length: 0.033  # L of each spring [m], >= 0
//     gravity: 9.81       # along -z [m/s^2], >= 0
//
// Points 0..M+1: point 0 fixed at the origin, points 1..M the free masses, point M+1 the
// controlled end.  State x = [positions (3 M), end (3), velocities (3 M)]: the free masses'
// positions [m], the end's position [m], the free masses' velocities [m/s].  Input u [m/s]:
// the end's velocity.
//
// Dynamics, with the spring force on point i from point i+1
// F_i = D (1 - L / |x_{i+1} - x_i|) (x_{i+1} - x_i):
//   x_i' = v_i,  v_i' = (F_i - F_{i-1}) / m - [0, 0, g]  (i = 1..M),  end' = u.
// A spring of zero length has no direction: keep the points apart (they are in any motion
// the model is meant for).  Parameter layout p = [m, D, L, g].
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/validation.hpp"
#include "problems/model_family.hpp"

namespace ocplab::problems {
namespace chain {
namespace {

constexpr int kMaxMasses = 9;

class ChainModel : public core::ModelBase<ChainModel> {
 public:
  explicit ChainModel(int masses) : masses_(masses) {
    if (masses < 1 || masses > kMaxMasses) {
      throw core::ValidationError("masses", "must be in 1.." + std::to_string(kMaxMasses) + " (got " +
                                                std::to_string(masses) + ")");
    }
  }
  [[nodiscard]] std::string name() const override { return "chain"; }
  [[nodiscard]] int nx() const override { return 6 * masses_ + 3; }
  [[nodiscard]] int nu() const override { return 3; }
  [[nodiscard]] int np() const override { return 4; }
  [[nodiscard]] std::vector<core::StateGroup> state_groups() const override {
    using core::GroupKind;
    const int n = 3 * masses_;
    return {{"positions", 0, n, GroupKind::vector},
            {"end", n, 3, GroupKind::vector},
            {"velocities", n + 3, n, GroupKind::vector}};
  }
  [[nodiscard]] std::vector<std::string> state_names() const override {
    std::vector<std::string> names;
    const char* axes[] = {"x", "y", "z"};
    for (int i = 1; i <= masses_; ++i) {
      for (const char* a : axes) names.push_back(std::string("p") + std::to_string(i) + a);
    }
    for (const char* a : axes) names.push_back(std::string("end_") + a);
    for (int i = 1; i <= masses_; ++i) {
      for (const char* a : axes) names.push_back(std::string("v") + std::to_string(i) + a);
    }
    return names;
  }
  [[nodiscard]] std::vector<std::string> input_names() const override { return {"end_vx", "end_vy", "end_vz"}; }

  void validate_parameters(std::span<const double> p) const override {
    Model::validate_parameters(p);
    core::require_positive("parameters.mass", p[0]);
    core::require_positive("parameters.stiffness", p[1]);
    core::require_nonnegative("parameters.rest_length", p[2]);
    core::require_nonnegative("parameters.gravity", p[3]);
  }

  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> p, std::span<T> xdot) const {
    using std::sqrt;
    const double m = p[0], stiffness = p[1], rest = p[2], g = p[3];
    const int n = 3 * masses_;
    // Point j's coordinate a (j = 0 the fixed origin, 1..M the masses, M + 1 the end).
    const auto point = [&](int j, int a) { return j == 0 ? T(0.0) : x[static_cast<std::size_t>(3 * (j - 1) + a)]; };
    // Force on point j from point j + 1, coordinate a, for j = 0..M.
    T previous[3] = {T(0.0), T(0.0), T(0.0)};
    for (int j = 0; j <= masses_; ++j) {
      T d[3];
      for (int a = 0; a < 3; ++a) d[a] = point(j + 1, a) - point(j, a);
      const T length = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const T scale = stiffness * (1.0 - rest / length);
      T force[3];
      for (int a = 0; a < 3; ++a) force[a] = scale * d[a];
      if (j >= 1) {
        // Mass j: pulled towards j + 1 by force, towards j - 1 by the previous spring.
        for (int a = 0; a < 3; ++a) {
          xdot[static_cast<std::size_t>(3 * (j - 1) + a)] = x[static_cast<std::size_t>(n + 3 + 3 * (j - 1) + a)];
          xdot[static_cast<std::size_t>(n + 3 + 3 * (j - 1) + a)] = (force[a] - previous[a]) * (1.0 / m);
        }
        xdot[static_cast<std::size_t>(n + 3 + 3 * (j - 1) + 2)] -= g;
      }
      for (int a = 0; a < 3; ++a) previous[a] = force[a];
    }
    for (int a = 0; a < 3; ++a) xdot[static_cast<std::size_t>(n + a)] = u[static_cast<std::size_t>(a)];
  }

 private:
  int masses_;
};

class ChainFamily : public ModelFamily {
 public:
  std::string name() const override { return "chain"; }
  std::string description() const override {
    return "hanging chain of masses and springs, one end fixed, the other's velocity the input (Wirsching 2006)";
  }

  ModelSetup build(const io::YamlReader& section) const override {
    int masses = 3;
    if (const auto node = section.optional("masses")) {
      masses = node->as_int();
      if (masses < 1 || masses > kMaxMasses) {
        node->fail("must be in 1.." + std::to_string(kMaxMasses) + " (got " + std::to_string(masses) + ")");
      }
    }
    const auto positive = [](double v) { return v > 0.0; };
    const auto nonnegative = [](double v) { return v >= 0.0; };
    const double mass = read_family_scalar(section, "mass", 0.033, positive, "must be positive");
    const double stiffness = read_family_scalar(section, "stiffness", 1.0, positive, "must be positive");
    const double rest = read_family_scalar(section, "rest_length", 0.033, nonnegative, "must be non-negative");
    const double gravity = read_family_scalar(section, "gravity", 9.81, nonnegative, "must be non-negative");
    section.reject_unknown_keys();
    ModelSetup setup;
    setup.model = std::make_shared<ChainModel>(masses);
    setup.parameters = {mass, stiffness, rest, gravity};
    setup.clearance_radius = 0.0;
    setup.properties = {{"masses", masses}, {"mass", mass}, {"stiffness", stiffness}, {"rest_length", rest},
                        {"gravity", gravity}};
    return setup;
  }
};

}  // namespace
}  // namespace chain

void register_model_family_chain() { register_model_family(std::make_shared<chain::ChainFamily>()); }

}  // namespace ocplab::problems
