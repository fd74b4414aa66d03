#pragma once
// The thesis's printed model tables, transcribed as data UNDER AUDIT: tests
// compare them with what the code derives from the stated geometry, and assert
// the findings recorded in docs/model-audit.md.  Nothing here is an expected
// output of our code.
#include <Eigen/Core>

namespace ocplab::testing::thesis {

// Eq. 5.8 and 5.4.
inline constexpr double kLambdaRpm = 9.428e-9;
inline constexpr double kK2OverK1 = 6.4e-3;
// Eqs. 5.10-5.11 (payload) and 5.13-5.15 (formation): positions about the composite CoM.
inline const Eigen::Vector3d kPayloadRsc(0, 0, 0.09961), kPayloadRp(0, 0, -0.10039);
inline const Eigen::Vector3d kFormationRsc1(0, -0.4, 0.06632), kFormationRsc2(0, 0.4, 0.06632),
    kFormationRp(0, 0, -0.13368);
// Eqs. 5.12 and 5.16.
inline constexpr double kPayloadMass = 12.047, kFormationMass = 18.094;
inline const Eigen::Vector3d kPayloadInertiaDiag(0.1774, 0.1825, 0.073886);
inline const Eigen::Vector3d kFormationInertiaDiag(2.4957, 0.37569, 2.5158);

inline Eigen::Matrix<double, 6, 6> a_single() {  // eq. 5.26
  Eigen::Matrix<double, 6, 6> a;
  a << 0, -0.7094, 0.7094, 0, -0.7094, 0.7094,  //
      -0.8192, 0.4096, 0.4096, -0.8192, 0.4096, 0.4096,  //
      0.5736, 0.5736, 0.5736, 0.5736, 0.5736, 0.5736,  //
      0, 0.0837, 0.0837, 0, -0.0837, -0.0837,  //
      -0.0967, -0.0483, 0.0483, 0.0967, 0.0483, -0.0483,  //
      -0.1276, 0.1276, -0.1276, 0.1276, -0.1276, 0.1276;
  return a;
}

inline Eigen::Matrix<double, 6, 6> a_payload() {  // eq. 5.27
  Eigen::Matrix<double, 6, 6> a;
  a << 0, -0.7094, 0.7094, 0, -0.7094, 0.7094,  //
      -0.8192, 0.4096, 0.4096, -0.8192, 0.4096, 0.4096,  //
      0.5736, 0.5736, 0.5736, 0.5736, 0.5736, 0.5736,  //
      0.8159, -0.3239, -0.3239, 0.8159, -0.4920, -0.4920,  //
      -0.0970, -0.7551, 0.7551, 0.0970, -0.6581, 0.6581,  //
      -0.1274, 0.1274, -0.1274, 0.1274, -0.1274, 0.1274;
  return a;
}

inline Eigen::Matrix<double, 6, 6> a_formation_1() {  // eq. 5.28
  Eigen::Matrix<double, 6, 6> a;
  a << 0, -0.70941, 0.70941, 0, -0.70941, 0.70941,  //
      -0.81915, 0.40958, 0.40958, -0.81915, 0.40958, 0.40958,  //
      0.57358, 0.57358, 0.57358, 0.57358, 0.57358, 0.57358,  //
      -0.1751, -0.17258, -0.17258, -0.1751, -0.34061, -0.34061,  //
      -0.097015, -0.095555, 0.095555, 0.097015, 0.0014593, -0.0014593,  //
      -0.12739, -0.15637, 0.15637, 0.12739, -0.41116, 0.41116;
  return a;
}

inline Eigen::Matrix<double, 6, 6> a_formation_2() {  // eq. 5.29
  Eigen::Matrix<double, 6, 6> a;
  a << 0, -0.70941, 0.70941, 0, -0.70941, 0.70941,  //
      -0.81915, 0.40958, 0.40958, -0.81915, 0.40958, 0.40958,  //
      0.57358, 0.57358, 0.57358, 0.57358, 0.57358, 0.57358,  //
      0.24194, 0.30719, 0.30719, 0.24194, 0.13916, 0.13916,  //
      -0.097015, -0.059343, 0.059343, 0.097015, 0.037672, -0.037672,  //
      -0.12739, 0.41116, -0.41116, 0.12739, 0.15637, -0.15637;
  return a;
}

}  // namespace ocplab::testing::thesis
