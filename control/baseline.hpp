#pragma once
// Baseline controllers of the free-flyer (issue 18), flying the same plant and
// tracking the same reference as the NMPC (docs/design.md "Baseline controllers",
// docs/energy.md):
//
//   pid        cascaded PID: position (PID on the position error, PD on velocity,
//              the plan's acceleration fed forward) -> the body force; attitude
//              (P on the rotation-vector error, a body-rate command) -> rate (PI)
//              -> the body moment, with the gyroscopic term compensated;
//   geometric  Lee, Leok and McClamroch's SE(3) tracking law (CDC 2010), fully
//              actuated: F = m (-kx e_x - kv e_v + a_d) in world axes, and
//              M = J (-kr e_R - kw e_Omega) + Omega x J Omega - J (Omega^ R'R_d Omega_d
//              - R'R_d Omega_d') with e_R = vee(R_d'R - R'R_d) / 2;
//   lqr        the infinite-horizon discrete LQR of the model linearized about
//              hover (model Jacobian in the tangent space, exact zero-order-hold
//              discretization at the control period, the DARE solved by the
//              structured doubling algorithm and checked); the error is the
//              tangent-space error in the reference's body axes, so one gain
//              serves every attitude (the free-flyer's dynamics are invariant
//              under rotation).
//
// All three end in a desired body wrench [F; M] (the lqr's is B(u_ref - K e)),
// turned into rotor forces by one allocation rule:
//
//   moment first, then force, each scaled: u_M = B^+ [0; M] scaled by the largest
//   a_M in [0, 1] that keeps it inside the input bounds; then u_F = B^+ [F; 0]
//   scaled by the largest a_F in [0, 1] that keeps u = a_M u_M + a_F u_F inside.
//
// B^+ is the pseudo-inverse (minimum-norm rotor forces) of the model's actuation
// matrix (6 x nu: one vehicle, or both vehicles of the formation).  Scaling keeps
// the direction of each wrench part, so a saturated rotor never turns a force
// request into a spurious moment (which clipping one rotor would do), and the
// moment comes first because an attitude error rotates every later force (the
// position can wait, the attitude cannot).  Bounds that exclude zero (a rotor
// that cannot stop) fall back to clamping B^+ [F; M].  The integrators of the pid
// stop while a part is scaled (anti-windup).
//
// Mass, inertia and B are the model's parameters (FreeFlyerModel's layout), so
// a grasp (set_parameters) re-derives them; other model families are rejected
// (core::ValidationError naming controller.scheme).
#include <Eigen/Core>
#include <string>

#include "core/ocp.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {

enum class BaselineKind { pid, geometric, lqr };
const char* to_string(BaselineKind kind);

using BaselineGains = problems::BaselineGains;

struct BaselineOptions {
  BaselineKind kind = BaselineKind::pid;
  BaselineGains gains{};
};

/// The infinite-horizon discrete LQR gain K (u = -K x) of x+ = A x + B u with stage
/// cost x'Qx + u'Ru: the stabilizing DARE solution by the structured doubling
/// algorithm.  Throws core::ValidationError(field, ...) when it does not converge or
/// the closed loop is not stable (an unstabilizable or undetectable pair).  P, when
/// given, receives the DARE's solution.
Eigen::MatrixXd dlqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const std::string& field, Eigen::MatrixXd* P = nullptr);

/// exp([A B; 0 0] ts) of the zero-order hold: Ad = e^{A ts}, Bd = int_0^ts e^{A s} ds B.
void zoh_discretize(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double ts, Eigen::MatrixXd& Ad,
                    Eigen::MatrixXd& Bd);

/// The allocation rule above: rotor forces u (nu) for the body wrench [F; M] within [lo, hi].
/// Returns the two scale factors (1 when nothing saturated).
struct Allocation {
  double moment_scale = 1.0;
  double force_scale = 1.0;
  bool clamped = false;  // the bounds exclude zero: B^+ w clamped
  [[nodiscard]] bool saturated() const { return clamped || moment_scale < 1.0 || force_scale < 1.0; }
};
Allocation allocate(const Eigen::MatrixXd& pinv, const Eigen::Matrix<double, 6, 1>& wrench, const Eigen::VectorXd& lo,
                    const Eigen::VectorXd& hi, Eigen::Ref<Eigen::VectorXd> u);

class BaselineController {
 public:
  /// Throws ValidationError("controller.scheme", ...) unless the OCP's model is the free-flyer's.
  BaselineController(const core::Ocp& ocp, const BaselineOptions& options);

  /// Mass, inertia, actuation (and the LQR gain) from the OCP's parameters.
  void set_parameters(const core::Ocp& ocp);
  /// Clears the integrators (a new flight).
  void reset();
  /// u (nu) for the measured state x, the reference state x_ref and input u_ref, within [lo, hi].
  void compute(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& x_ref,
               const Eigen::Ref<const Eigen::VectorXd>& u_ref, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
               Eigen::Ref<Eigen::VectorXd> u);

  [[nodiscard]] const Eigen::MatrixXd& lqr_gain() const { return K_; }  // nu x 12 (lqr only)
  [[nodiscard]] const Eigen::MatrixXd& actuation() const { return B_; }
  [[nodiscard]] const Allocation& last_allocation() const { return last_; }

 private:
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  Vec6 pid_wrench(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& x_ref,
                  const Vec6& wrench_ref);
  Vec6 geometric_wrench(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& x_ref,
                        const Vec6& w_ref) const;
  Vec6 lqr_wrench(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& x_ref,
                  const Eigen::Ref<const Eigen::VectorXd>& u_ref);

  BaselineOptions options_;
  double ts_ = 0.1;
  int nu_ = 0;
  double mass_ = 1.0;
  Eigen::Matrix3d J_ = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d J_inv_ = Eigen::Matrix3d::Identity();
  Eigen::MatrixXd B_;     // 6 x nu
  Eigen::MatrixXd pinv_;  // nu x 6
  Eigen::MatrixXd K_;     // nu x 12
  Eigen::VectorXd du_;    // scratch (nu)
  Eigen::Vector3d i_p_ = Eigen::Vector3d::Zero();  // pid: integrated position error [m s]
  Eigen::Vector3d i_w_ = Eigen::Vector3d::Zero();  // pid: integrated rate error [rad]
  Eigen::Vector3d pending_p_ = Eigen::Vector3d::Zero(), pending_w_ = Eigen::Vector3d::Zero();  // this tick's errors
  Allocation last_{};
};

}  // namespace ocplab::control
