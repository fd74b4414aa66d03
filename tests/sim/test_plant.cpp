#include "sim/plant.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <random>

#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"
#include "problems/freeflyer/rigid_transform.hpp"

namespace ocplab::sim {
namespace {

namespace fr = problems::freeflyer;

const Eigen::Vector3d kZero = Eigen::Vector3d::Zero();

State13 make_state(const Eigen::Vector3d& p, const Eigen::Vector3d& v, const Eigen::Quaterniond& q,
                   const Eigen::Vector3d& w) {
  State13 x;
  x << p, v, q.w(), q.x(), q.y(), q.z(), w;
  return x;
}

State13 random_state(std::mt19937& rng) {
  std::normal_distribution<double> n;
  const Eigen::Quaterniond q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
  return make_state({n(rng), n(rng), n(rng)}, {n(rng), n(rng), n(rng)}, q, {n(rng), n(rng), n(rng)});
}

fr::RotorAero aero_with(bool drag, bool lag) {
  fr::RotorAero a = fr::space_cobot_rotor_aero();
  a.drag = drag;
  a.motor_lag = lag;
  return a;
}

PlantOptions tight() {
  PlantOptions o;
  o.cvode.rtol = 1e-12;
  o.cvode.atol = 1e-14;
  return o;
}

PlantBody vehicle(const std::string& name, const State13& x, bool drag = false, bool lag = false) {
  PlantBody b;
  b.body.name = name;
  b.body.mass = fr::space_cobot().mass;
  b.body.inertia = fr::space_cobot().inertia;
  b.body.vehicle = fr::space_cobot();
  b.state = x;
  b.aero = {aero_with(drag, lag)};
  return b;
}

PlantBody payload(const std::string& name, const State13& x, double mass = 6.0,
                  const Eigen::Matrix3d& inertia = Eigen::Vector3d(0.006, 0.006, 0.006).asDiagonal()) {
  PlantBody b;
  b.body.name = name;
  b.body.mass = mass;
  b.body.inertia = inertia;
  b.state = x;
  return b;
}

std::vector<double> model_forces(const fr::RigidAssembly& a, const std::vector<double>& rpm) {
  std::vector<double> f(rpm.size());
  for (const fr::VehicleMount& m : a.vehicles) {
    for (Eigen::Index i = 0; i < m.actuation.cols(); ++i) {
      const auto j = static_cast<std::size_t>(m.first_input + i);
      f[j] = fr::rpm_to_force(rpm[j], m.design.lambda_rpm);
    }
  }
  return f;
}

Eigen::Matrix<double, 13, 1> model_xdot(const fr::RigidAssembly& a, const State13& x, const std::vector<double>& rpm) {
  const fr::FreeFlyerModel model = fr::FreeFlyerModel::for_assembly(a);
  const std::vector<double> f = model_forces(a, rpm);
  Eigen::VectorXd xdot(13);
  model.evaluate(x, Eigen::Map<const Eigen::VectorXd>(f.data(), static_cast<Eigen::Index>(f.size())),
                 model.parameters(a), xdot);
  return xdot;
}

std::vector<double> random_rpm(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(-9000.0, 9000.0);
  std::vector<double> r(static_cast<std::size_t>(n));
  for (double& v : r) v = u(rng);
  return r;
}

// The rotor drag of eqs. 5.18-5.19 written in world axes, independently of rotor_aero:
// [sum F_D; sum (r x F_D + M_R)] about the CoM.
Eigen::Matrix<double, 6, 1> world_drag(const fr::RigidAssembly& a, const State13& x, const std::vector<double>& rpm) {
  const fr::RotorAero aero = fr::space_cobot_rotor_aero();
  const Eigen::Matrix3d r = Eigen::Quaterniond(x[6], x[7], x[8], x[9]).toRotationMatrix();
  const Eigen::Vector3d v = x.segment<3>(3);
  const Eigen::Vector3d w = r * x.segment<3>(10);
  Eigen::Matrix<double, 6, 1> out = Eigen::Matrix<double, 6, 1>::Zero();
  for (const fr::VehicleMount& m : a.vehicles) {
    for (std::size_t i = 0; i < m.design.rotors.size(); ++i) {
      const Eigen::Vector3d hub = r * (m.offset + m.rotation * m.design.rotors[i].position);
      const Eigen::Vector3d axis = r * m.rotation * m.design.rotors[i].axis;
      const Eigen::Vector3d vh = v + w.cross(hub);
      const Eigen::Vector3d perp = vh - vh.dot(axis) * axis;
      const double speed = std::abs(rpm[static_cast<std::size_t>(m.first_input) + i]);
      const Eigen::Vector3d fd = -speed * aero.drag_constant * perp;
      out.head<3>() += fd;
      out.tail<3>() += hub.cross(fd) + speed * aero.rolling_moment_constant * perp;
    }
  }
  return out;
}

TEST(Plant, AccelerationsEqualThePredictionModelWithoutDragForAllConfigurations) {
  std::mt19937 rng(3);
  for (const std::string& name : fr::configuration_names()) {
    const fr::RigidAssembly a = fr::configuration_by_name(name);
    for (int trial = 0; trial < 5; ++trial) {
      const State13 x = random_state(rng);
      Plant plant = Plant::from_assembly(a, x, std::vector<fr::RotorAero>(a.vehicles.size(), aero_with(false, false)));
      const std::vector<double> rpm = random_rpm(rng, a.num_inputs());
      plant.set_commands(rpm);
      const Eigen::VectorXd d = plant.cluster_derivative(0);
      const Eigen::Matrix<double, 13, 1> m = model_xdot(a, plant.cluster_state(0), rpm);
      EXPECT_LT((d.head<13>() - m).cwiseAbs().maxCoeff(), 1e-12) << name;
    }
  }
}

TEST(Plant, WithDragTheDifferenceIsExactlyTheRotorDrag) {
  std::mt19937 rng(4);
  for (const std::string& name : fr::configuration_names()) {
    const fr::RigidAssembly a = fr::configuration_by_name(name);
    const State13 x = random_state(rng);
    Plant plant = Plant::from_assembly(a, x, std::vector<fr::RotorAero>(a.vehicles.size(), aero_with(true, false)));
    const std::vector<double> rpm = random_rpm(rng, a.num_inputs());
    plant.set_commands(rpm);
    const State13 xc = plant.cluster_state(0);
    const ClusterAcceleration acc = plant.acceleration(a.bodies[0].name);
    const Eigen::Matrix<double, 13, 1> m = model_xdot(a, xc, rpm);
    const Eigen::Matrix<double, 6, 1> drag = world_drag(a, xc, rpm);
    const Eigen::Matrix3d r = Eigen::Quaterniond(xc[6], xc[7], xc[8], xc[9]).toRotationMatrix();
    const Eigen::Vector3d lin = drag.head<3>() / a.mass;
    const Eigen::Vector3d ang = a.inertia.inverse() * (r.transpose() * drag.tail<3>());
    ASSERT_GT(lin.norm(), 1e-6) << name;  // the drag is not negligible here
    EXPECT_LT((acc.linear - m.segment<3>(3) - lin).cwiseAbs().maxCoeff(), 1e-12) << name;
    EXPECT_LT((acc.angular - m.segment<3>(10) - ang).cwiseAbs().maxCoeff(), 1e-12) << name;
  }
}

TEST(Plant, DragVanishesAtZeroVelocity) {
  std::mt19937 rng(5);
  const fr::RigidAssembly a = fr::formation_configuration();
  const State13 x = make_state({1, 2, 3}, Eigen::Vector3d::Zero(), Eigen::Quaterniond(0.9, 0.1, -0.3, 0.2).normalized(),
                               Eigen::Vector3d::Zero());
  Plant plant = Plant::from_assembly(a, x, std::vector<fr::RotorAero>(2, aero_with(true, false)));
  const std::vector<double> rpm = random_rpm(rng, a.num_inputs());
  plant.set_commands(rpm);
  EXPECT_EQ(plant.rotor_wrench("cobot1").drag, fr::Wrench::Zero());
  EXPECT_EQ(plant.rotor_wrench("cobot2").drag, fr::Wrench::Zero());
  const Eigen::Matrix<double, 13, 1> m = model_xdot(a, plant.cluster_state(0), rpm);
  EXPECT_LT((plant.cluster_derivative(0).head<13>() - m).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Plant, MotorLagRisesWithTauUpAndFallsWithTauDown) {
  PlantOptions o;
  o.cvode.rtol = 1e-10;
  Plant plant = Plant::from_bodies({vehicle("cobot1", make_state(kZero, kZero, Eigen::Quaterniond::Identity(), kZero), false, true)}, o);
  const fr::RotorAero aero = fr::space_cobot_rotor_aero();
  plant.set_commands("cobot1", std::vector<double>(6, 5000.0));
  ASSERT_TRUE(plant.advance(aero.time_constant_up).ok());
  for (double s : plant.rotor_speeds_rpm("cobot1")) EXPECT_NEAR(s / 5000.0, 1.0 - std::exp(-1.0), 1e-6);

  plant.set_rotor_speeds_rpm("cobot1", std::vector<double>(6, 5000.0));
  plant.set_commands("cobot1", std::vector<double>(6, 0.0));
  ASSERT_TRUE(plant.advance(aero.time_constant_down).ok());
  for (double s : plant.rotor_speeds_rpm("cobot1")) EXPECT_NEAR(s / 5000.0, std::exp(-1.0), 1e-6);
}

TEST(Plant, CommandsAreClampedToTheRotorLimit) {
  Plant plant = Plant::from_bodies({vehicle("cobot1", make_state(kZero, kZero, Eigen::Quaterniond::Identity(), kZero), false, true)});
  plant.set_commands("cobot1", std::vector<double>{20000, -20000, 500, 0, 9999, -10001});
  const std::vector<double> c = plant.commands("cobot1");
  EXPECT_EQ(c, (std::vector<double>{10000, -10000, 500, 0, 9999, -10000}));
  ASSERT_TRUE(plant.advance(1.0).ok());
  const std::vector<double> s = plant.rotor_speeds_rpm("cobot1");
  for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR(s[i], c[i], 1e-6 * 10000) << i;
}

TEST(Plant, ConstantThrustFreeFlightMatchesTheClosedForm) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(0.8, 0.2, -0.4, 0.1).normalized();
  const Eigen::Vector3d p0(1.0, -2.0, 0.5), v0(0.3, 0.1, -0.2);
  Plant plant = Plant::from_bodies({vehicle("cobot1", make_state(p0, v0, q, kZero))}, tight());
  // Equal speeds: the six thrusts sum to a pure force along body z (no torque).
  plant.set_commands("cobot1", std::vector<double>(6, 6000.0));
  const Eigen::Vector3d f_body = plant.rotor_wrench("cobot1").thrust.head<3>();
  ASSERT_LT(plant.rotor_wrench("cobot1").thrust.tail<3>().norm(), 1e-15);
  const Eigen::Vector3d a = q.toRotationMatrix() * f_body / fr::space_cobot().mass;
  for (int k = 1; k <= 20; ++k) {
    ASSERT_TRUE(plant.advance(0.1).ok());
    const double t = 0.1 * k;
    const State13 x = plant.body_state("cobot1");
    EXPECT_LT((x.head<3>() - (p0 + v0 * t + 0.5 * a * t * t)).cwiseAbs().maxCoeff(), 1e-8) << t;
    EXPECT_LT((x.segment<3>(3) - (v0 + a * t)).cwiseAbs().maxCoeff(), 1e-8) << t;
  }
  EXPECT_NEAR(plant.time(), 2.0, 1e-12);
}

TEST(Plant, ConstantDisturbanceForceOnAPayloadMatchesTheClosedForm) {
  const Eigen::Vector3d v0(0.0, 0.5, 0.0);
  Plant plant = Plant::from_bodies({payload("box", make_state(kZero, v0, Eigen::Quaterniond::Identity(), kZero))}, tight());
  const Eigen::Vector3d f(0.6, 0.0, -1.2);
  plant.set_disturbance("box", f, Eigen::Vector3d::Zero());
  ASSERT_TRUE(plant.advance(3.0).ok());
  const State13 x = plant.body_state("box");
  EXPECT_LT((x.head<3>() - (v0 * 3.0 + 0.5 * f / 6.0 * 9.0)).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(Plant, TorqueFreeTumblingConservesAngularMomentumAndEnergy) {
  const Eigen::Matrix3d j = Eigen::Vector3d(0.5, 1.0, 1.5).asDiagonal();
  const State13 x0 = make_state({0.1, 0.2, 0.3}, {0.0, 0.0, 0.1}, Eigen::Quaterniond(0.3, 0.1, 0.9, -0.2).normalized(),
                                {0.05, 2.0, 0.05});  // near the intermediate axis: it flips
  Plant plant = Plant::from_bodies({payload("tumbler", x0, 2.0, j)}, tight());
  const Eigen::Vector3d l0 = plant.angular_momentum();
  const double e0 = plant.kinetic_energy();
  double w_y_min = 10.0;
  for (int k = 0; k < 100; ++k) {
    ASSERT_TRUE(plant.advance(0.1).ok());
    const State13 x = plant.body_state("tumbler");
    EXPECT_LT(std::abs(x.segment<4>(6).norm() - 1.0), 1e-9);
    w_y_min = std::min(w_y_min, x[11]);
  }
  EXPECT_LT(w_y_min, 0.0);  // it did tumble
  EXPECT_LT((plant.angular_momentum() - l0).norm() / l0.norm(), 1e-8);
  EXPECT_LT(std::abs(plant.kinetic_energy() - e0) / e0, 1e-8);
}

// Two moving free bodies, the second a payload: attaching conserves momentum exactly.
Plant two_free_bodies(const PlantOptions& options = {}) {
  const State13 xa = make_state({0.2, -0.1, 0.3}, {0.4, -0.3, 0.2}, Eigen::Quaterniond(0.9, 0.1, 0.2, -0.3).normalized(),
                                {0.3, -0.5, 0.8});
  const State13 xb = make_state({0.25, 0.05, 0.05}, {-0.2, 0.1, 0.6}, Eigen::Quaterniond(0.2, -0.7, 0.1, 0.4).normalized(),
                                {-1.0, 0.4, 0.2});
  return Plant::from_bodies(
      {vehicle("cobot1", xa), payload("cuboid", xb, 6.0, fr::shape_inertia(fr::Shape::cuboid({0.5, 0.8, 0.1}), 6.0))},
      options);
}

double rel(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).norm() / std::max(1.0, b.norm()); }

TEST(Plant, AttachConservesMomentumAndBuildsTheComposite) {
  Plant plant = two_free_bodies();
  const Eigen::Vector3d p0 = plant.linear_momentum();
  const Eigen::Vector3d l0 = plant.angular_momentum();
  const State13 xa = plant.body_state("cobot1");
  const State13 xb = plant.body_state("cuboid");
  const double e0 = plant.kinetic_energy();

  plant.attach("cobot1", "cuboid");
  ASSERT_EQ(plant.num_clusters(), 1);
  EXPECT_EQ(plant.cluster_of("cobot1"), plant.cluster_of("cuboid"));
  EXPECT_LT(rel(plant.linear_momentum(), p0), 1e-12);
  EXPECT_LT(rel(plant.angular_momentum(), l0), 1e-12);
  EXPECT_LT(plant.kinetic_energy(), e0);  // a perfectly inelastic joint dissipates

  // The composite equals compose() of the bodies placed where they were, in world axes.
  const auto place = [](const std::string& name, const fr::Body& proto, const State13& x) {
    fr::Body b = proto;
    b.name = name;
    b.position = x.head<3>();
    b.rotation = Eigen::Quaterniond(x[6], x[7], x[8], x[9]).toRotationMatrix();
    return b;
  };
  fr::Body cobot;
  cobot.mass = fr::space_cobot().mass;
  cobot.inertia = fr::space_cobot().inertia;
  fr::Body cuboid;
  cuboid.mass = 6.0;
  cuboid.inertia = fr::shape_inertia(fr::Shape::cuboid({0.5, 0.8, 0.1}), 6.0);
  const fr::RigidAssembly world = fr::compose({place("cobot1", cobot, xa), place("cuboid", cuboid, xb)});
  const fr::RigidAssembly& merged = plant.cluster_assembly(0);
  const State13 xc = plant.cluster_state(0);
  const Eigen::Matrix3d rc = Eigen::Quaterniond(xc[6], xc[7], xc[8], xc[9]).toRotationMatrix();
  EXPECT_NEAR(merged.mass, world.mass, 1e-14);
  EXPECT_LT((rc * merged.inertia * rc.transpose() - world.inertia).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_LT((xc.head<3>() - world.com).cwiseAbs().maxCoeff(), 1e-14);
  // The cluster keeps the first body's axes, and the bodies stay where they were.
  EXPECT_LT((xc.segment<4>(6) - xa.segment<4>(6)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((plant.body_state("cuboid").head<3>() - xb.head<3>()).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT(std::abs(std::abs(plant.body_state("cuboid").segment<4>(6).dot(xb.segment<4>(6))) - 1.0), 1e-14);
}

TEST(Plant, DetachKeepsMomentumAndTheRigidVelocityField) {
  Plant plant = two_free_bodies(tight());
  plant.attach("cobot1", "cuboid");
  ASSERT_TRUE(plant.advance(0.7).ok());
  const Eigen::Vector3d p0 = plant.linear_momentum();
  const Eigen::Vector3d l0 = plant.angular_momentum();
  const double e0 = plant.kinetic_energy();
  const State13 xa = plant.body_state("cobot1");
  const State13 xb = plant.body_state("cuboid");
  plant.detach("cuboid");
  ASSERT_EQ(plant.num_clusters(), 2);
  EXPECT_NE(plant.cluster_of("cobot1"), plant.cluster_of("cuboid"));
  EXPECT_LT(rel(plant.linear_momentum(), p0), 1e-12);
  EXPECT_LT(rel(plant.angular_momentum(), l0), 1e-12);
  EXPECT_NEAR(plant.kinetic_energy(), e0, 1e-12 * e0);  // a split along the rigid field keeps energy
  for (const auto& [name, before] : {std::pair{"cobot1", xa}, std::pair{"cuboid", xb}}) {
    const State13 after = plant.body_state(name);
    EXPECT_LT((after - before).cwiseAbs().maxCoeff(), 1e-12) << name;
  }
  ASSERT_TRUE(plant.advance(0.5).ok());
  EXPECT_LT(rel(plant.linear_momentum(), p0), 1e-9);
  EXPECT_LT(rel(plant.angular_momentum(), l0), 1e-9);
}

TEST(Plant, GraspingThePayloadGivesThePayloadConfigurationModel) {
  // The vehicle at rest at the origin, the sphere 0.2 m below: attach, then the plant
  // accelerates like the payload configuration's prediction model.
  const State13 rest = make_state(kZero, kZero, Eigen::Quaterniond::Identity(), kZero);
  State13 below = rest;
  below[2] = -0.2;
  Plant plant = Plant::from_bodies(
      {vehicle("cobot1", rest), payload("sphere", below, 6.0, fr::shape_inertia(fr::Shape::sphere(0.05), 6.0))});
  plant.attach("cobot1", "sphere");
  const fr::RigidAssembly a = fr::payload_configuration();
  EXPECT_LT((plant.cluster_assembly(0).inertia - a.inertia).cwiseAbs().maxCoeff(), 1e-14);
  std::mt19937 rng(8);
  const std::vector<double> rpm = random_rpm(rng, 6);
  plant.set_commands(rpm);
  const Eigen::Matrix<double, 13, 1> m = model_xdot(a, plant.cluster_state(0), rpm);
  EXPECT_LT((plant.cluster_derivative(0).head<13>() - m).cwiseAbs().maxCoeff(), 1e-12);
  // The sphere's state is the rigid transform of the cluster's.
  const State13 xs = fr::transform_state_to_point(plant.cluster_state(0), a.bodies[1].position);
  EXPECT_LT((plant.body_state("sphere").head<6>() - xs.head<6>()).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Plant, FormationFromAnAssemblySplitsIntoPartsOnDetach) {
  const fr::RigidAssembly a = fr::formation_configuration();
  Plant plant = Plant::from_assembly(a, make_state(kZero, {0.1, 0, 0}, Eigen::Quaterniond::Identity(), {0, 0, 0.2}));
  EXPECT_EQ(plant.vehicle_names(), (std::vector<std::string>{"cobot1", "cobot2"}));
  EXPECT_EQ(plant.num_inputs(), 12);
  const Eigen::Vector3d l0 = plant.angular_momentum();
  plant.detach("cuboid");  // the two vehicles stay joined to each other (assembly: all joined)
  EXPECT_EQ(plant.num_clusters(), 2);
  EXPECT_EQ(plant.cluster_of("cobot1"), plant.cluster_of("cobot2"));
  plant.detach("cobot1");
  EXPECT_EQ(plant.num_clusters(), 3);
  EXPECT_LT(rel(plant.angular_momentum(), l0), 1e-12);
}

TEST(Plant, AttachAndDetachRejectBadNames) {
  Plant plant = two_free_bodies();
  const auto message = [](auto&& f) {
    try {
      f();
    } catch (const core::ValidationError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message([&] { plant.attach("cobot1", "cobot1"); }), "attach: cannot attach 'cobot1' to itself");
  EXPECT_EQ(message([&] { plant.attach("cobot1", "ghost"); }), "attach: unknown body 'ghost'");
  EXPECT_EQ(message([&] { plant.detach("cuboid"); }), "detach: 'cuboid' is not attached to anything");
  EXPECT_EQ(message([&] { (void)plant.body_state("ghost"); }), "body: unknown body 'ghost'");
  EXPECT_EQ(message([&] { plant.set_commands("cuboid", std::vector<double>(6, 0.0)); }),
            "commands[cuboid]: 'cuboid' is not a vehicle");
  EXPECT_EQ(plant.num_clusters(), 2);
}

TEST(Plant, APointMassCannotBecomeAFreeBody) {
  fr::RigidAssembly a = fr::AssemblyBuilder()
                            .add_vehicle("cobot1", fr::space_cobot())
                            .add_payload("pt", fr::Shape::point(), 1.0, Eigen::Vector3d(0, 0, -0.2))
                            .build();
  Plant plant({PlantCluster{a, make_state(kZero, kZero, Eigen::Quaterniond::Identity(), kZero), {}}});
  try {
    plant.detach("pt");
    FAIL() << "accepted";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(std::string(e.what()), "detach: 'pt' would be a free body without rotational inertia");
  }
  EXPECT_EQ(plant.num_clusters(), 1);
  EXPECT_EQ(plant.cluster_of("pt"), plant.cluster_of("cobot1"));
}

TEST(Plant, BadInputsAreRejectedWithTheFieldNamed) {
  const State13 rest = make_state(kZero, kZero, Eigen::Quaterniond::Identity(), kZero);
  const auto message = [](auto&& f) {
    try {
      f();
    } catch (const core::ValidationError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message([&] { Plant::from_bodies({vehicle("cobot1", rest), payload("p", rest, -1.0)}); }),
            "bodies[1].mass: must be positive (got -1)");
  EXPECT_EQ(message([&] {
              Plant::from_bodies({payload("p", rest, 1.0, Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal())});
            }),
            "bodies[0].inertia: not positive definite");
  State13 bad = rest;
  bad.segment<4>(6) *= 1.2;
  EXPECT_EQ(message([&] { Plant::from_bodies({vehicle("cobot1", bad)}); }),
            "initial_state[cobot1].q: not a unit quaternion (norm 1.2)");
  bad = rest;
  bad[4] = std::nan("");
  EXPECT_EQ(message([&] { Plant::from_bodies({vehicle("cobot1", bad)}); }),
            "initial_state[cobot1].v[1]: must be finite (got nan)");
  EXPECT_EQ(message([&] { Plant::from_bodies({vehicle("cobot1", rest), vehicle("cobot1", rest)}); }),
            "bodies[1].name: duplicate body name 'cobot1'");
  PlantBody bad_aero = vehicle("cobot1", rest);
  bad_aero.aero[0].time_constant_up = -1.0;
  EXPECT_EQ(message([&] { Plant::from_bodies({bad_aero}); }), "bodies[0].aero[0].time_constant_up: must be positive (got -1)");
  fr::RigidAssembly a = fr::payload_configuration();
  a.bodies[1].mass = 0.0;
  EXPECT_EQ(message([&] { Plant({PlantCluster{a, rest, {}}}); }), "clusters[0].bodies[1].mass: must be positive (got 0)");
  PlantOptions o;
  o.cvode.rtol = -1.0;
  EXPECT_NE(message([&] { Plant::from_bodies({vehicle("cobot1", rest)}, o); }).find("options.cvode.rtol"),
            std::string::npos);

  Plant plant = Plant::from_bodies({vehicle("cobot1", rest)});
  std::vector<double> c(6, 100.0);
  c[3] = std::nan("");
  EXPECT_EQ(message([&] { plant.set_commands(c); }), "commands[3]: must be finite (got nan)");
  EXPECT_EQ(message([&] { plant.set_commands("cobot1", c); }), "commands[cobot1][3]: must be finite (got nan)");
  EXPECT_EQ(message([&] { plant.set_commands(std::vector<double>(5, 0.0)); }),
            "commands: expected 6 rotor speeds (got 5)");
  EXPECT_EQ(message([&] { (void)plant.advance(-0.1); }), "dt: must be finite and non-negative (got -0.1)");
  EXPECT_EQ(message([&] { plant.set_disturbance("cobot1", Eigen::Vector3d(0, std::nan(""), 0), Eigen::Vector3d::Zero()); }),
            "disturbance[cobot1].force[1]: must be finite (got nan)");
  EXPECT_EQ(plant.commands("cobot1"), std::vector<double>(6, 0.0));  // nothing half-applied
}

TEST(Plant, IntegratorFailureIsAStatusAndLeavesTheStateUntouched) {
  PlantOptions o;
  o.cvode.max_steps = 2;
  const State13 x0 = make_state(kZero, {0.1, 0, 0}, Eigen::Quaterniond::Identity(), {0.1, 0.2, 0.3});
  Plant plant = Plant::from_bodies({vehicle("cobot1", x0, true, true)}, o);
  plant.set_commands("cobot1", std::vector<double>(6, 8000.0));
  const core::Status s = plant.advance(10.0);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code, core::StatusCode::integrator_failure) << core::describe(s);
  EXPECT_NE(s.message.find("cobot1"), std::string::npos);
  EXPECT_EQ(plant.time(), 0.0);
  EXPECT_EQ(plant.body_state("cobot1"), x0);
}

TEST(Plant, AReversingRotorBrakesWithTauDownThroughZeroThenSpinsUpWithTauUp) {
  // Omega(0) = s0 against the command c: Omega = c + (s0 - c) e^(-t / tau_down) until
  // it passes zero at t1 = tau_down ln((c - s0) / c), then c (1 - e^(-(t - t1) / tau_up)).
  PlantOptions o;
  o.cvode.rtol = 1e-10;
  Plant plant = Plant::from_bodies({vehicle("cobot1", make_state(kZero, kZero, Eigen::Quaterniond::Identity(), kZero), false, true)}, o);
  const fr::RotorAero aero = fr::space_cobot_rotor_aero();
  const std::vector<double> s0{-1000, 1000, -1500, 2500, -100, 3000};
  const std::vector<double> c{2000, -2000, 500, -6000, 8000, -3000};
  plant.set_rotor_speeds_rpm("cobot1", s0);
  plant.set_commands("cobot1", c);
  const double t = 0.05;
  ASSERT_TRUE(plant.advance(t).ok());
  const std::vector<double> speed = plant.rotor_speeds_rpm("cobot1");
  for (std::size_t k = 0; k < 6; ++k) {
    const double t1 = aero.time_constant_down * std::log((c[k] - s0[k]) / c[k]);
    ASSERT_LT(t1, t) << k;
    const double expected = c[k] * (1.0 - std::exp(-(t - t1) / aero.time_constant_up));
    EXPECT_NEAR(speed[k], expected, 1e-6 * std::abs(c[k])) << k;
  }
  EXPECT_EQ(plant.counters().lag_switches, 6);
  EXPECT_EQ(plant.counters().failures, 0);
  // Stepping on across the command change instead of restarting: the same solution (to
  // CVODE's tolerance), the same switches.
  o.restart_on_command = false;
  Plant stepped = Plant::from_bodies({vehicle("cobot1", make_state(kZero, kZero, Eigen::Quaterniond::Identity(), kZero), false, true)}, o);
  ASSERT_TRUE(stepped.advance(0.01).ok());  // a history to step on with
  stepped.set_rotor_speeds_rpm("cobot1", s0);
  stepped.set_commands("cobot1", c);
  ASSERT_TRUE(stepped.advance(t).ok());
  for (std::size_t k = 0; k < 6; ++k) EXPECT_NEAR(stepped.rotor_speeds_rpm("cobot1")[k], speed[k], 1e-9 * std::abs(c[k])) << k;
  EXPECT_EQ(stepped.counters().lag_switches, 6);
  // The same commands again: the rotors spin the commanded way now, no more switches.
  ASSERT_TRUE(plant.advance(t).ok());
  EXPECT_EQ(plant.counters().lag_switches, 6);
}

TEST(Plant, RigidMotionFollowsTheExactMotorLagAcrossACommandChange) {
  // Rotor forces B^+ [F; 0] as rpm commands c_i: from rest every rotor spins up with tau_up,
  // Omega_i(t) = c_i h(t), h = 1 - e^{-t / tau_up}, so the rotor forces are h^2 B^+ [F; 0]
  // and the body accelerates by h^2 F / m without turning.  At t1 the commands halve: h falls
  // toward 1/2 with tau_down.  Reference: h in closed form, v and p by Simpson's rule.
  const fr::VehicleDesign design = fr::space_cobot();
  const fr::RotorAero aero = aero_with(false, true);
  const Eigen::MatrixXd B = fr::actuation_matrix(design);
  Eigen::Matrix<double, 6, 1> wrench;
  wrench << 0.3, -0.2, 0.4, 0.0, 0.0, 0.0;
  const Eigen::VectorXd f = B.transpose() * (B * B.transpose()).ldlt().solve(wrench);
  std::vector<double> c(6), half(6);
  for (std::size_t k = 0; k < 6; ++k) {
    c[k] = fr::force_to_rpm(f[static_cast<Eigen::Index>(k)], design.lambda_rpm);
    half[k] = 0.5 * c[k];
  }
  const double t1 = 0.03, t2 = 0.1, m = design.mass;
  const double h1 = -std::expm1(-t1 / aero.time_constant_up);
  const auto h = [&](double t) {
    return t <= t1 ? -std::expm1(-t / aero.time_constant_up)
                   : 0.5 + (h1 - 0.5) * std::exp(-(t - t1) / aero.time_constant_down);
  };
  // v(T) = F/m int_0^T h^2, p(T) = F/m int_0^T (T - s) h(s)^2 ds, each piece by Simpson.
  const auto simpson = [&](double a, double b, auto&& g) {
    const int n = 20000;
    const double dh = (b - a) / n;
    double sum = g(a) + g(b);
    for (int i = 1; i < n; ++i) sum += (i % 2 == 1 ? 4.0 : 2.0) * g(a + i * dh);
    return sum * dh / 3.0;
  };
  const auto h2 = [&](double s) { return h(s) * h(s); };
  const double iv = simpson(0.0, t1, h2) + simpson(t1, t2, h2);
  const auto lever = [&](double s) { return (t2 - s) * h(s) * h(s); };
  const double ip = simpson(0.0, t1, lever) + simpson(t1, t2, lever);
  const Eigen::Vector3d F = wrench.head<3>();
  for (const bool restart : {true, false}) {
    PlantOptions o = tight();
    o.restart_on_command = restart;
    Plant plant = Plant::from_bodies(
        {vehicle("cobot1", make_state(kZero, kZero, Eigen::Quaterniond::Identity(), kZero), false, true)}, o);
    plant.set_commands("cobot1", c);
    ASSERT_TRUE(plant.advance(t1).ok());
    plant.set_commands("cobot1", half);
    ASSERT_TRUE(plant.advance(t2 - t1).ok());
    const State13 x = plant.body_state("cobot1");
    const Eigen::Vector3d v_ref = F / m * iv, p_ref = F / m * ip;
    EXPECT_LT((x.segment<3>(3) - v_ref).norm(), 1e-9 * v_ref.norm()) << restart;
    EXPECT_LT((x.head<3>() - p_ref).norm(), 1e-9 * p_ref.norm()) << restart;
    EXPECT_LT(x.tail<3>().norm(), 1e-10) << restart;  // no moment: no rotation
    const std::vector<double> speed = plant.rotor_speeds_rpm("cobot1");
    for (std::size_t k = 0; k < 6; ++k) EXPECT_NEAR(speed[k], c[k] * h(t2), 1e-9 * std::abs(c[k])) << k;
    EXPECT_EQ(plant.counters().restarts, restart ? 2 : 1);
  }
}

TEST(Plant, ObservedDerivativeTakesTheLagModeOfTheCurrentSpeed) {
  Plant plant = Plant::from_bodies({vehicle("cobot1", make_state(kZero, kZero, Eigen::Quaterniond::Identity(), kZero), false, true)});
  const fr::RotorAero aero = fr::space_cobot_rotor_aero();
  plant.set_rotor_speeds_rpm("cobot1", std::vector<double>(6, -1000.0));
  plant.set_commands("cobot1", std::vector<double>(6, 2000.0));  // braking first: tau_down
  const Eigen::VectorXd d = plant.cluster_derivative(0);
  for (int k = 0; k < 6; ++k) EXPECT_DOUBLE_EQ(d[13 + k], 3000.0 / aero.time_constant_down) << k;
}

}  // namespace
}  // namespace ocplab::sim
