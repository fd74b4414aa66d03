// Model family "planar": a free-flyer floating on an air-bearing table, the 2-D
// test bed of the thesis's Sec. 1.2.2 (x, y, yaw and their rates; thrusters in
// the plane of the table).
//
//   model:
//     family: planar
//     mass: 10.0              # [kg], > 0                                   (default 10)
//     inertia: 0.25           # Izz about the reference point [kg m^2], > 0 (default 0.25)
//     friction: 0.0           # linear air-bearing drag c [N s/m], >= 0     (default 0)
//     clearance_radius: 0.3   # r_clear of eq. 6.12 [m], must enclose every thruster (default 0.3)
//     thrusters:              # default: the 8-thruster layout below
//       - {position: [0.2, 0.2], direction: [-1, 0]}   # r_i [m] and unit d_i, body frame
//       - ...
//
// State x = [px, py, yaw, vx, vy, yaw_rate]: position [m] and velocity [m/s] of the
// reference point in the table's inertial frame, yaw [rad] of the body x axis from
// the table's x axis (counter-clockwise), yaw rate [rad/s].  Input u_i [N] is the
// force of thruster i along its body-fixed direction d_i, applied at r_i.
//
// Dynamics (R(yaw) the 2-D rotation, F = sum u_i d_i, tau = sum u_i (r_i x d_i)_z):
//   p' = v,  v' = (R(yaw) F - c v) / m,  yaw' = yaw_rate,  yaw_rate' = tau / Izz.
// The drag c acts on translation only (the bearing pads' viscous shear); no
// gravity term: the table is level.
//
// Thruster forces are signed in the model.  A real cold-gas valve only pushes,
// but the sign is an input bound (u_i in [0, f_max]) that every backend already
// handles, while the dynamics stay linear in u either way: an opposed pair of
// nozzles is two thrusters with opposite d_i and bounds u >= 0, a reversible
// actuator (reaction wheel arm, ducted fan) is one thruster with symmetric
// bounds.  Validation therefore asks for what signed forces need: the 3 x n
// thrust matrix [d_i; (r_i x d_i)_z] has rank 3.  The default layout also
// positively spans the wrench space, so it works with u >= 0 as well.
//
// Default layout: a 0.4 m square body with one x- and one y-nozzle at each
// corner (sx a, sy a), a = 0.2 m, corners in the order (+,+), (-,+), (-,-), (+,-);
// the exhausts point outwards, so the forces point inwards:
//   thruster 2k+1: direction (-sx, 0), torque arm  sx sy a,
//   thruster 2k+2: direction (0, -sy), torque arm -sx sy a.
// Pairs on the same side give pure forces, diagonal pairs pure couples.
//
// Parameter layout p (np = 3 + 4 n): [m, Izz, c, then per thruster d_x, d_y, r_x, r_y].
// Inputs are named f1..fn, in the order of the thrusters.
#include <Eigen/SVD>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/validation.hpp"
#include "problems/model_family.hpp"

namespace ocplab::problems {
namespace planar {
namespace {

/// Tolerance on |d_i| - 1 for thruster directions (YAML and parameter vectors).
constexpr double kUnitTolerance = 1e-6;
/// Rank test of the thrust matrix: smallest over largest singular value.
constexpr double kRankTolerance = 1e-9;

struct Thruster {
  Eigen::Vector2d position;   // r_i in the body frame [m]
  Eigen::Vector2d direction;  // unit d_i in the body frame
};

/// The 3 x n matrix mapping thruster forces to the body wrench [Fx, Fy, tau_z].
Eigen::Matrix3Xd thrust_matrix(const std::vector<Thruster>& thrusters) {
  Eigen::Matrix3Xd b(3, static_cast<Eigen::Index>(thrusters.size()));
  for (std::size_t i = 0; i < thrusters.size(); ++i) {
    const Thruster& t = thrusters[i];
    const auto col = static_cast<Eigen::Index>(i);
    b(0, col) = t.direction.x();
    b(1, col) = t.direction.y();
    b(2, col) = t.position.x() * t.direction.y() - t.position.y() * t.direction.x();
  }
  return b;
}

/// Numerical rank of the thrust matrix (0..3).
int wrench_rank(const std::vector<Thruster>& thrusters) {
  if (thrusters.empty()) return 0;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(thrust_matrix(thrusters));
  const Eigen::VectorXd s = svd.singularValues();
  int rank = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    if (s[i] > kRankTolerance * s[0]) ++rank;
  }
  return rank;
}

std::string rank_message(int rank) {
  return "the thrusters span a wrench space of rank " + std::to_string(rank) +
         " < 3 (force x, force y and torque z must all be reachable)";
}

std::vector<Thruster> default_thrusters() {
  constexpr double a = 0.2;
  const double corners[4][2] = {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}};
  std::vector<Thruster> out;
  for (const auto& c : corners) {
    const Eigen::Vector2d r(c[0] * a, c[1] * a);
    out.push_back({r, Eigen::Vector2d(-c[0], 0.0)});
    out.push_back({r, Eigen::Vector2d(0.0, -c[1])});
  }
  return out;
}

class PlanarModel : public core::ModelBase<PlanarModel> {
 public:
  static constexpr int kNx = 6;
  // Parameter layout (see the file comment).
  static constexpr int kMass = 0;
  static constexpr int kInertia = 1;
  static constexpr int kFriction = 2;
  static constexpr int kThrusters = 3;
  static constexpr int kPerThruster = 4;  // d_x, d_y, r_x, r_y

  /// A model of nu thrusters, 1 <= nu <= kMaxDimension.
  explicit PlanarModel(int nu) : nu_(nu) {
    if (nu < 1 || nu > kMaxDimension) {
      throw core::ValidationError("nu", "must be in 1.." + std::to_string(kMaxDimension) + " (got " +
                                            std::to_string(nu) + ")");
    }
  }

  [[nodiscard]] std::string name() const override { return "planar"; }
  [[nodiscard]] int nx() const override { return kNx; }
  [[nodiscard]] int nu() const override { return nu_; }
  [[nodiscard]] int np() const override { return kThrusters + kPerThruster * nu_; }

  [[nodiscard]] std::vector<core::StateGroup> state_groups() const override {
    using core::GroupKind;
    return {{"p", 0, 2, GroupKind::vector},
            {"yaw", 2, 1, GroupKind::angle},
            {"v", 3, 2, GroupKind::vector},
            {"yaw_rate", 5, 1, GroupKind::vector}};
  }
  [[nodiscard]] std::vector<std::string> state_names() const override {
    return {"px", "py", "yaw", "vx", "vy", "yaw_rate"};
  }
  [[nodiscard]] std::vector<std::string> input_names() const override {
    std::vector<std::string> names;
    for (int i = 0; i < nu_; ++i) names.push_back("f" + std::to_string(i + 1));
    return names;
  }

  /// Also checks mass > 0, Izz > 0, c >= 0, unit directions and rank 3.
  void validate_parameters(std::span<const double> p) const override {
    Model::validate_parameters(p);
    core::require_positive("parameters.mass", p[kMass]);
    core::require_positive("parameters.inertia", p[kInertia]);
    core::require_nonnegative("parameters.friction", p[kFriction]);
    const std::vector<Thruster> thrusters = thrusters_of(p);
    for (std::size_t i = 0; i < thrusters.size(); ++i) {
      const double norm = thrusters[i].direction.norm();
      if (std::abs(norm - 1.0) > kUnitTolerance) {
        throw core::ValidationError("parameters.thrusters[" + std::to_string(i) + "].direction",
                                    "must be a unit vector (norm " + core::format_number(norm) + ")");
      }
    }
    const int rank = wrench_rank(thrusters);
    if (rank < 3) throw core::ValidationError("parameters.thrusters", rank_message(rank));
  }

  /// The parameter vector (throws if the thruster count differs from nu).
  [[nodiscard]] std::vector<double> parameters(double mass, double inertia, double friction,
                                               const std::vector<Thruster>& thrusters) const {
    if (static_cast<int>(thrusters.size()) != nu_) {
      throw core::ValidationError("thrusters", "expected " + std::to_string(nu_) + " (got " +
                                                   std::to_string(thrusters.size()) + ")");
    }
    std::vector<double> p(static_cast<std::size_t>(np()));
    p[kMass] = mass;
    p[kInertia] = inertia;
    p[kFriction] = friction;
    for (int i = 0; i < nu_; ++i) {
      const Thruster& t = thrusters[static_cast<std::size_t>(i)];
      double* q = p.data() + kThrusters + kPerThruster * i;
      q[0] = t.direction.x();
      q[1] = t.direction.y();
      q[2] = t.position.x();
      q[3] = t.position.y();
    }
    validate_parameters(p);
    return p;
  }

  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> p, std::span<T> xdot) const {
    // Body-frame force [N] and torque about the reference point [N m].
    T fx(0.0);
    T fy(0.0);
    T tau(0.0);
    for (int i = 0; i < nu_; ++i) {
      const double* q = p.data() + kThrusters + kPerThruster * i;
      const double arm = q[2] * q[1] - q[3] * q[0];  // (r_i x d_i)_z
      fx += q[0] * u[i];
      fy += q[1] * u[i];
      tau += arm * u[i];
    }
    using std::cos;
    using std::sin;
    const T c = cos(x[2]);
    const T s = sin(x[2]);
    const double inv_mass = 1.0 / p[kMass];
    const double drag = p[kFriction];
    xdot[0] = x[3];
    xdot[1] = x[4];
    xdot[2] = x[5];
    xdot[3] = (c * fx - s * fy - drag * x[3]) * inv_mass;
    xdot[4] = (s * fx + c * fy - drag * x[4]) * inv_mass;
    xdot[5] = tau * (1.0 / p[kInertia]);
  }

 private:
  [[nodiscard]] std::vector<Thruster> thrusters_of(std::span<const double> p) const {
    std::vector<Thruster> out;
    for (int i = 0; i < nu_; ++i) {
      const double* q = p.data() + kThrusters + kPerThruster * i;
      out.push_back({Eigen::Vector2d(q[2], q[3]), Eigen::Vector2d(q[0], q[1])});
    }
    return out;
  }

  int nu_;
};

/// A finite 2-vector at `node`.
Eigen::Vector2d read_vector2(const io::YamlReader& node) {
  const Eigen::Vector2d v = node.as_vector(2);
  if (!v.allFinite()) node.fail("must be finite");
  return v;
}

std::vector<Thruster> read_thrusters(const io::YamlReader& list) {
  if (!list.is_sequence()) list.fail("must be a list of {position: [x, y], direction: [dx, dy]}");
  std::vector<Thruster> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const io::YamlReader t = list[i];
    if (!t.is_map()) t.fail("must be a map {position: [x, y], direction: [dx, dy]}");
    Thruster thruster{read_vector2(t["position"]), Eigen::Vector2d::Zero()};
    const io::YamlReader d = t["direction"];
    thruster.direction = read_vector2(d);
    const double norm = thruster.direction.norm();
    if (std::abs(norm - 1.0) > kUnitTolerance) {
      d.fail("must be a unit vector (norm " + core::format_number(norm) + ", tolerance " +
             core::format_number(kUnitTolerance) + ")");
    }
    t.reject_unknown_keys();
    out.push_back(thruster);
  }
  if (static_cast<int>(out.size()) > core::VectorFunction::kMaxDimension) {
    list.fail("at most " + std::to_string(core::VectorFunction::kMaxDimension) + " thrusters (got " +
              std::to_string(out.size()) + ")");
  }
  const int rank = wrench_rank(out);
  if (rank < 3) list.fail(rank_message(rank));
  return out;
}

class PlanarFamily : public ModelFamily {
 public:
  std::string name() const override { return "planar"; }
  std::string description() const override {
    return "free-flyer on an air-bearing table (x, y, yaw; thrusters in the plane; Sec. 1.2.2)";
  }

  ModelSetup build(const io::YamlReader& section) const override {
    const double mass = read_family_scalar(section, "mass", 10.0, [](double v) { return v > 0.0; }, "must be positive");
    const double inertia =
        read_family_scalar(section, "inertia", 0.25, [](double v) { return v > 0.0; }, "must be positive");
    const double friction =
        read_family_scalar(section, "friction", 0.0, [](double v) { return v >= 0.0; }, "must be non-negative");
    const double clearance = read_family_scalar(
        section, "clearance_radius", 0.3, [](double v) { return v >= 0.0; }, "must be non-negative");
    const auto list = section.optional("thrusters");
    const std::vector<Thruster> thrusters = list ? read_thrusters(*list) : default_thrusters();
    section.reject_unknown_keys();

    // The clearance circle is about the reference point and must contain the body,
    // hence every thruster.
    for (std::size_t i = 0; i < thrusters.size(); ++i) {
      const double reach = thrusters[i].position.norm();
      if (reach > clearance) {
        const std::string msg = "clearance radius " + core::format_number(clearance) + " m does not enclose thruster " +
                                std::to_string(i) + " at " + core::format_number(reach) + " m";
        if (section.has("clearance_radius")) section["clearance_radius"].fail(msg);
        section.fail(msg + " (set clearance_radius)");
      }
    }

    auto model = std::make_shared<PlanarModel>(static_cast<int>(thrusters.size()));
    ModelSetup setup;
    setup.parameters = model->parameters(mass, inertia, friction, thrusters);
    setup.model = std::move(model);
    setup.clearance_radius = clearance;
    setup.properties = {{"mass", mass}, {"inertia", inertia}, {"friction", friction}, {"thrusters", nlohmann::json::array()}};
    for (const Thruster& t : thrusters) {
      setup.properties["thrusters"].push_back({{"position", {t.position.x(), t.position.y()}},
                                               {"direction", {t.direction.x(), t.direction.y()}}});
    }
    return setup;
  }

  double input_from_unit(double value, const std::string& unit, const io::YamlReader& where) const override {
    if (unit.empty() || unit == "N") return value;
    where.fail("unknown input unit '" + unit + "' (the planar family's inputs are thruster forces: N)");
  }
};

}  // namespace
}  // namespace planar

void register_model_family_planar() { register_model_family(std::make_shared<planar::PlanarFamily>()); }

}  // namespace ocplab::problems
