#pragma once
// The prediction model of the free-flyer (eqs. 4.1, 4.22, 4.34):
//   pdot = v,  vdot = R(q) F / m,  qdot = 0.5 q (x) [0, w],
//   wdot = J^-1 (M - w x J w),   [F; M] = B u,
// with x = [p(3), v(3), q(4: w, x, y, z), w(3)] and u the rotor forces in N.
// One class serves every configuration: mass, inertia and the actuation matrix
// B = [A_1 ... A_k] are runtime parameters, so grasping a payload changes p
// only.  A change of the input count (6 -> 12) needs a model of the new nu.
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/quaternion.hpp"
#include "problems/freeflyer/assembly.hpp"

namespace ocplab::problems::freeflyer {

class FreeFlyerModel : public core::ModelBase<FreeFlyerModel> {
 public:
  static constexpr int kNx = 13;
  // Parameter layout: [mass, J (row-major, 9), J^-1 (row-major, 9), B (6 x nu, column-major)].
  static constexpr int kMass = 0;
  static constexpr int kInertia = 1;
  static constexpr int kInertiaInverse = 10;
  static constexpr int kActuation = 19;

  /// A model with nu inputs (6 per vehicle); `input_names` optional (default u0..).
  explicit FreeFlyerModel(int nu, std::vector<std::string> input_names = {});
  /// A model sized and named for the assembly.
  static FreeFlyerModel for_assembly(const RigidAssembly& assembly);

  [[nodiscard]] std::string name() const override { return "freeflyer"; }
  [[nodiscard]] int nx() const override { return kNx; }
  [[nodiscard]] int nu() const override { return nu_; }
  [[nodiscard]] int np() const override { return kActuation + 6 * nu_; }
  /// p (inertial position), v (inertial velocity), q (attitude), w (body angular velocity).
  [[nodiscard]] std::vector<core::StateGroup> state_groups() const override;
  [[nodiscard]] std::vector<std::string> state_names() const override;
  [[nodiscard]] std::vector<std::string> input_names() const override;
  /// Also checks mass > 0, J symmetric positive definite and J^-1 J = I.
  void validate_parameters(std::span<const double> p) const override;

  /// The hand-derived Jacobian (test: FreeFlyerModel.AnalyticJacobianEqualsAd).
  bool analytic_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         std::span<const double> p, Eigen::Ref<Eigen::VectorXd> xdot, Eigen::Ref<Eigen::MatrixXd> fx,
                         Eigen::Ref<Eigen::MatrixXd> fu) const override;
  [[nodiscard]] bool has_analytic_jacobian() const override { return true; }
  [[nodiscard]] std::vector<std::vector<int>> analytic_jacobian_pattern() const override;

  /// The parameter vector of an assembly (throws if its input count differs from nu).
  [[nodiscard]] std::vector<double> parameters(const RigidAssembly& assembly) const;
  /// The same from raw values.
  [[nodiscard]] std::vector<double> parameters(double mass, const Eigen::Matrix3d& inertia,
                                               const Eigen::MatrixXd& actuation) const;

  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> p, std::span<T> xdot) const {
    using core::Quat;
    using core::Vec3;
    // Body wrench [F; M] = B u.
    std::array<T, 6> wrench{};
    const double* b = p.data() + kActuation;
    for (int j = 0; j < nu_; ++j) {
      for (int r = 0; r < 6; ++r) wrench[r] += b[6 * j + r] * u[j];
    }
    const Quat<T> q{x[6], x[7], x[8], x[9]};
    const Vec3<T> w{x[10], x[11], x[12]};
    const Vec3<T> acc = core::rotate(q, Vec3<T>{wrench[0], wrench[1], wrench[2]});
    const double inv_mass = 1.0 / p[kMass];
    const double* jm = p.data() + kInertia;
    const double* ji = p.data() + kInertiaInverse;
    Vec3<T> jw;
    for (int r = 0; r < 3; ++r) jw[r] = jm[3 * r] * w[0] + jm[3 * r + 1] * w[1] + jm[3 * r + 2] * w[2];
    const Vec3<T> gyro = core::cross(w, jw);
    const Vec3<T> net{wrench[3] - gyro[0], wrench[4] - gyro[1], wrench[5] - gyro[2]};
    const Quat<T> qdot = core::quat_kinematics(q, w);
    for (int i = 0; i < 3; ++i) {
      xdot[i] = x[3 + i];
      xdot[3 + i] = acc[i] * inv_mass;
      xdot[10 + i] = ji[3 * i] * net[0] + ji[3 * i + 1] * net[1] + ji[3 * i + 2] * net[2];
    }
    for (int i = 0; i < 4; ++i) xdot[6 + i] = qdot[i];
  }

 private:
  int nu_;
  std::vector<std::string> input_names_;
};

}  // namespace ocplab::problems::freeflyer
