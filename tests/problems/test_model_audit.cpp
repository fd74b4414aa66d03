// The audit of docs/model-audit.md: every model table of the thesis (eqs. 5.9,
// 5.12, 5.16, 5.26-5.29 and the constants they rest on) against our derivation
// from the stated geometry.  Agreements are asserted to the printed precision;
// disagreements are asserted together with the derived explanation.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "problems/freeflyer/configurations.hpp"
#include "tests/problems/thesis_tables.hpp"

namespace ocplab::problems::freeflyer {
namespace {

namespace thesis = ocplab::testing::thesis;

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

/// Half a unit in the last printed place of a table with `digits` decimals.
double print_tolerance(int digits) { return 0.5 * std::pow(10.0, -digits) + 1e-12; }

/// The K2/K1 that best reproduces a printed single-vehicle table: A_N is affine
/// in k (moment rows lose k w_i u_i), so this is a one-variable least squares.
double fit_k2_over_k1(const Eigen::MatrixXd& printed, const VehicleDesign& design, const Eigen::Vector3d& offset) {
  VehicleDesign no_reaction = design;
  no_reaction.k2_over_k1 = 0.0;
  const Eigen::MatrixXd a0 = actuation_matrix(no_reaction, offset);
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(6, 6);  // dA/dk
  for (int i = 0; i < 6; ++i) w.col(i).tail<3>() = -design.rotors[i].spin * a0.col(i).head<3>();
  const Eigen::MatrixXd r = printed - a0;
  return (w.array() * r.array()).sum() / w.squaredNorm();
}

/// The vehicle offset c_off that best reproduces a printed table's moment rows:
/// M_i = c x u_i + const_i is linear in c (18 equations, 3 unknowns).
Eigen::Vector3d fit_offset(const Eigen::MatrixXd& printed, const VehicleDesign& design) {
  const Eigen::MatrixXd a0 = actuation_matrix(design);
  Eigen::MatrixXd lhs(18, 3);
  Eigen::VectorXd rhs(18);
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d u = a0.col(i).head<3>();
    Eigen::Matrix3d minus_skew_u;  // c x u = -[u]x c
    minus_skew_u << 0, u.z(), -u.y(), -u.z(), 0, u.x(), u.y(), -u.x(), 0;
    lhs.middleRows<3>(3 * i) = minus_skew_u;
    rhs.segment<3>(3 * i) = printed.col(i).tail<3>() - a0.col(i).tail<3>();
  }
  return lhs.colPivHouseholderQr().solve(rhs);
}

TEST(ModelAudit, PropulsionConstantsEq5_4And5_8) {
  const VehicleDesign v = space_cobot();
  EXPECT_NEAR(v.lambda_rpm, thesis::kLambdaRpm, 0.0005e-9);  // 9.4284e-9 vs printed 9.428e-9
  EXPECT_NEAR(v.k2_over_k1, thesis::kK2OverK1, 0.05e-3);     // 6.4195e-3 vs printed 6.4e-3
  // Eq. 5.3 rounds K1 to 3.39e-5; lambda = 3.39e-5/3600 would be 9.417e-9, so the
  // printed lambda comes from the unrounded K1.
  EXPECT_GT(std::abs(3.39e-5 / 3600.0 - thesis::kLambdaRpm), 0.01e-9);
}

TEST(ModelAudit, RotorAxisUsesCosPhiNotCosTheta) {
  // Eq. 4.9 prints u_z = cos(theta_i); the printed A_N (row Fz = 0.5736 = cos 55 deg
  // for every rotor) and the geometry use cos(phi_i).
  const Eigen::MatrixXd a = actuation_matrix(space_cobot());
  EXPECT_LT(max_abs(a.row(2) - thesis::a_single().row(2)), print_tolerance(4));
  for (int i = 0; i < 6; ++i) {
    const double theta = i * 60.0 * M_PI / 180.0;
    EXPECT_GT(std::abs(std::cos(theta) - thesis::a_single()(2, i)), 0.07);
  }
}

TEST(ModelAudit, SingleActuationEq5_26UsedK2OverK1Of6e3) {
  const VehicleDesign v = space_cobot();
  const Eigen::MatrixXd derived = actuation_matrix(v);
  const Eigen::MatrixXd printed = thesis::a_single();
  // Force rows agree to the printed digits.
  EXPECT_LT(max_abs(derived.topRows<3>() - printed.topRows<3>()), print_tolerance(4));
  // Moment rows do not: up to 3.3e-4 off, beyond the print precision.
  const double moment_gap = max_abs(derived.bottomRows<3>() - printed.bottomRows<3>());
  EXPECT_GT(moment_gap, 2.5e-4);
  EXPECT_LT(moment_gap, 4e-4);
  // The table is reproduced by K2/K1 = 6.0e-3 instead of eq. 5.4's 6.42e-3.
  const double k_fit = fit_k2_over_k1(printed, v, Eigen::Vector3d::Zero());
  EXPECT_NEAR(k_fit, 6.0e-3, 0.05e-3);
  VehicleDesign refit = v;
  refit.k2_over_k1 = 6.0e-3;
  EXPECT_LT(max_abs(actuation_matrix(refit) - printed), print_tolerance(4));
}

TEST(ModelAudit, PayloadPositionsEq5_10And5_11Agree) {
  const RigidAssembly a = payload_configuration();
  EXPECT_NEAR(a.mass, thesis::kPayloadMass, 5e-4);
  EXPECT_LT((a.bodies[0].position - thesis::kPayloadRsc).cwiseAbs().maxCoeff(), print_tolerance(5));
  EXPECT_LT((a.bodies[1].position - thesis::kPayloadRp).cwiseAbs().maxCoeff(), print_tolerance(5));
}

TEST(ModelAudit, PayloadInertiaEq5_12XYEntriesAreNotReproducible) {
  const RigidAssembly a = payload_configuration();
  // Jzz (no parallel-axis term for an offset along z) agrees.
  EXPECT_NEAR(a.inertia(2, 2), thesis::kPayloadInertiaDiag.z(), 5e-7);
  // Jxx and Jyy: derived 0.1641 and 0.1691 against printed 0.1774 and 0.1825.
  EXPECT_NEAR(a.inertia(0, 0) - thesis::kPayloadInertiaDiag.x(), -0.0133, 0.0005);
  EXPECT_NEAR(a.inertia(1, 1) - thesis::kPayloadInertiaDiag.y(), -0.0134, 0.0005);
  // The thesis's own positions (5.10, 5.11) with its masses give our value, so the
  // printed Jxx/Jyy contradict the thesis's inputs, not our derivation.
  const VehicleDesign v = space_cobot();
  const double jp = 0.4 * 6.0 * 0.05 * 0.05;
  const double from_thesis_positions = v.inertia(0, 0) + v.mass * std::pow(thesis::kPayloadRsc.z(), 2) + jp +
                                       6.0 * std::pow(thesis::kPayloadRp.z(), 2);
  EXPECT_NEAR(from_thesis_positions, a.inertia(0, 0), 1e-5);
  EXPECT_TRUE(a.inertia.isDiagonal(1e-15));
}

TEST(ModelAudit, PayloadActuationEq5_27UsedTenTimesTheCoMOffset) {
  const RigidAssembly a = payload_configuration();
  const Eigen::MatrixXd derived = a.vehicles[0].actuation;
  const Eigen::MatrixXd printed = thesis::a_payload();
  EXPECT_LT(max_abs(derived.topRows<3>() - printed.topRows<3>()), print_tolerance(4));
  EXPECT_LT(max_abs(derived.row(5) - printed.row(5)), print_tolerance(4));
  // Mx and My are off by up to 0.74 (e.g. printed 0.8159 vs derived 0.0816).
  EXPECT_GT(max_abs(derived.middleRows<2>(3) - printed.middleRows<2>(3)), 0.5);
  // The printed rows are reproduced by c_off = (0, 0, 0.996) m: ten times the
  // derived 0.0996 m (a decimal-point slip of eq. 5.10's 0.09961).
  const Eigen::Vector3d c_fit = fit_offset(printed, a.vehicles[0].design);
  EXPECT_NEAR(c_fit.z() / a.vehicles[0].offset.z(), 10.0, 0.02);
  EXPECT_NEAR(c_fit.x(), 0.0, 1e-3);
  EXPECT_NEAR(c_fit.y(), 0.0, 1e-3);
  EXPECT_LT(max_abs(actuation_matrix(a.vehicles[0].design, 10.0 * a.vehicles[0].offset) - printed), 3 * print_tolerance(4));
}

TEST(ModelAudit, FormationMassPositionsAndInertiaEq5_13To5_16Agree) {
  const RigidAssembly a = formation_configuration();
  EXPECT_NEAR(a.mass, thesis::kFormationMass, 5e-4);
  EXPECT_LT((a.bodies[0].position - thesis::kFormationRsc1).cwiseAbs().maxCoeff(), print_tolerance(5));
  EXPECT_LT((a.bodies[1].position - thesis::kFormationRsc2).cwiseAbs().maxCoeff(), print_tolerance(5));
  EXPECT_LT((a.bodies[2].position - thesis::kFormationRp).cwiseAbs().maxCoeff(), print_tolerance(5));
  EXPECT_NEAR(a.inertia(0, 0), thesis::kFormationInertiaDiag.x(), print_tolerance(4));
  EXPECT_NEAR(a.inertia(1, 1), thesis::kFormationInertiaDiag.y(), print_tolerance(5));
  EXPECT_NEAR(a.inertia(2, 2), thesis::kFormationInertiaDiag.z(), print_tolerance(4));
  EXPECT_TRUE(a.inertia.isDiagonal(1e-12));
}

/// The formation with K2/K1 rounded to eq. 5.4's printed 6.4e-3.
RigidAssembly formation_with_rounded_k2_over_k1() {
  VehicleDesign v = space_cobot();
  v.k2_over_k1 = thesis::kK2OverK1;
  return AssemblyBuilder()
      .add_vehicle("cobot1", v, Eigen::Vector3d(0.0, -0.4, 0.0))
      .add_vehicle("cobot2", v, Eigen::Vector3d(0.0, 0.4, 0.0))
      .add_payload("cuboid", Shape::cuboid(Eigen::Vector3d(0.5, 0.8, 0.1)), 6.0, Eigen::Vector3d(0.0, 0.0, -0.2))
      .build();
}

TEST(ModelAudit, FormationActuationVehicle1Eq5_28Agrees) {
  // With the unrounded K2/K1 = 6.4195e-3 the entries differ by at most 2e-5 ...
  const RigidAssembly a = formation_configuration();
  const double gap = max_abs(a.vehicles[0].actuation - thesis::a_formation_1());
  EXPECT_GT(gap, 1e-5);
  EXPECT_LT(gap, 2e-5);
  // ... and with eq. 5.4's rounded 6.4e-3 they agree to the 5 printed digits.
  EXPECT_LT(max_abs(formation_with_rounded_k2_over_k1().vehicles[0].actuation - thesis::a_formation_1()), 5e-6);
}

TEST(ModelAudit, FormationActuationVehicle2Eq5_29UsedAWrongVerticalOffset) {
  const RigidAssembly a = formation_with_rounded_k2_over_k1();
  const Eigen::MatrixXd derived = a.vehicles[1].actuation;
  const Eigen::MatrixXd printed = thesis::a_formation_2();
  EXPECT_LT(max_abs(derived.topRows<3>() - printed.topRows<3>()), 5e-6);
  EXPECT_LT(max_abs(derived.row(5) - printed.row(5)), 5e-6);
  EXPECT_GT(max_abs(derived.middleRows<2>(3) - printed.middleRows<2>(3)), 0.03);
  // Printed rows imply c_off = (0, 0.4, 0.0153) m for vehicle 2, while the
  // symmetric layout (and the thesis's own 5.14 and 5.28) put it at z = 0.0663 m.
  const Eigen::Vector3d c_fit = fit_offset(printed, a.vehicles[1].design);
  EXPECT_NEAR(c_fit.y(), 0.4, 1e-4);
  EXPECT_NEAR(c_fit.z(), 0.0153, 2e-4);
  EXPECT_NEAR(a.vehicles[1].offset.z(), thesis::kFormationRsc2.z(), 5e-6);
  const Eigen::Vector3d c_fit_1 = fit_offset(thesis::a_formation_1(), a.vehicles[0].design);
  EXPECT_NEAR(c_fit_1.z(), a.vehicles[0].offset.z(), 1e-4);
}

}  // namespace
}  // namespace ocplab::problems::freeflyer
