#include "core/validation.hpp"

#include <gtest/gtest.h>

#include <functional>

namespace ocplab::core {
namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ValidationError& e) {
    return e.what();
  }
  return "";
}

TEST(Validation, MessagesNameTheField) {
  EXPECT_EQ(message_of([] { require_positive("bodies[1].mass", -2.0); }), "bodies[1].mass: must be positive (got -2)");
  EXPECT_EQ(message_of([] { require_positive("m", std::nan("")); }), "m: must be finite (got nan)");
  Eigen::Vector3d v(1.0, INFINITY, 0.0);
  EXPECT_EQ(message_of([&] { require_finite("offset", v); }), "offset[1]: must be finite (got inf)");
  Eigen::Matrix3d j = Eigen::Matrix3d::Identity();
  j(2, 2) = -1.0;
  EXPECT_EQ(message_of([&] { require_spd("vehicles[0].inertia", j); }), "vehicles[0].inertia: not positive definite");
  j(2, 2) = 1.0;
  j(0, 1) = 0.5;
  EXPECT_EQ(message_of([&] { require_spd("J", j); }), "J: must be symmetric");
  Eigen::Vector4d q(1.0, 0.2, 0.0, 0.0);
  EXPECT_NE(message_of([&] { require_unit_quaternion("x0.q", q); }).find("x0.q: not a unit quaternion"),
            std::string::npos);
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(0, 0) = -1.0;
  EXPECT_EQ(message_of([&] { require_rotation("R", reflection); }), "R: not a rotation matrix");
}

TEST(Validation, RequireValidPrefixesOptionFields) {
  struct Opts {
    bool is_valid(std::string* e) const {
      *e = "substeps: must be at least 1";
      return false;
    }
  };
  EXPECT_EQ(message_of([] { require_valid("rk4", Opts{}); }), "rk4.substeps: must be at least 1");
}

}  // namespace
}  // namespace ocplab::core
