// Sensing and estimation (simulation.sensor, control/sensing.hpp): the odometry
// sensor's statistics (white noise std, bias random walk growing as walk sqrt(t)),
// determinism, the manifold EKF's prediction Jacobian against finite differences,
// its covariance staying symmetric positive definite, NaN samples rejected, the EKF
// beating the raw samples in flight, experiments flying with the realistic preset,
// sampling without integrator restarts, outputs, and bad settings named.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "control/closed_loop.hpp"
#include "control/experiment.hpp"
#include "control/run_output.hpp"
#include "control/sensing.hpp"
#include "core/quaternion.hpp"
#include "core/validation.hpp"
#include "integrators/rk4.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/scenario.hpp"
#include "sim/plant.hpp"
#include "tests/support/allocation_counter.hpp"
#include "tests/support/flight_scenarios.hpp"

namespace ocplab::control {
namespace {

using problems::Scenario;
using problems::SensorSettings;
using testing::setpoint_run;
using testing::shipped;

const core::Model& freeflyer_model() {
  static const Scenario s = shipped("step");
  return *s.model.model;
}

/// A free-flyer state away from the identity: position, velocity, attitude, rate.
Eigen::VectorXd some_state() {
  Eigen::VectorXd x(13);
  x << 0.3, -1.2, 5.0, 0.05, -0.02, 0.01, 0.0, 0.0, 0.0, 0.0, 0.02, -0.03, 0.04;
  const Eigen::Vector4d q = Eigen::Vector4d(0.9, 0.1, -0.3, 0.2).normalized();
  x.segment<4>(6) = q;
  return x;
}

/// The tangent difference y (-) x of the free-flyer (dp, dv, dtheta, dw).
Eigen::VectorXd tangent_error(const Eigen::VectorXd& y, const Eigen::VectorXd& x) {
  const core::TangentSpace t(freeflyer_model());
  Eigen::VectorXd d(t.ndx());
  t.minus(y, x, d);
  return d;
}

TEST(OdometrySensor, WhiteNoiseHasTheConfiguredStandardDeviation) {
  SensorSettings s;
  s.noise_p = 0.01;
  s.noise_v = 0.02;
  s.noise_theta = 0.017;
  s.noise_w = 0.003;
  OdometrySensor sensor(freeflyer_model(), s, 42);
  const Eigen::VectorXd x = some_state();
  const int n = 20000;
  Eigen::VectorXd y(13), sum = Eigen::VectorXd::Zero(12), sq = Eigen::VectorXd::Zero(12);
  for (int k = 0; k < n; ++k) {
    sensor.sample(0.01 * k, x, y);
    ASSERT_NEAR(y.segment<4>(6).norm(), 1.0, 1e-12);
    const Eigen::VectorXd d = tangent_error(y, x);
    sum += d;
    sq += d.cwiseAbs2();
  }
  const double expected[4] = {s.noise_p, s.noise_v, s.noise_theta, s.noise_w};
  for (int i = 0; i < 12; ++i) {
    const double sigma = expected[i / 3];
    const double mean = sum[i] / n;
    const double sd = std::sqrt(sq[i] / n - mean * mean);
    // Std of the sample std ~ sigma / sqrt(2n) = 0.5 %; of the mean sigma / sqrt(n).
    EXPECT_NEAR(sd / sigma, 1.0, 0.03) << i;
    EXPECT_LT(std::abs(mean), 5.0 * sigma / std::sqrt(n)) << i;
  }
}

TEST(OdometrySensor, BiasRandomWalkGrowsAsTheSquareRootOfTime) {
  SensorSettings s;
  s.bias_walk_p = 1e-3;
  s.bias_walk_theta = 1e-4;
  s.bias_walk_w = 4e-5;
  const int sensors = 300, samples = 1600;  // 16 s at 100 Hz
  const Eigen::VectorXd x = some_state();
  Eigen::VectorXd y(13);
  Eigen::VectorXd var_quarter = Eigen::VectorXd::Zero(12), var_end = Eigen::VectorXd::Zero(12);
  for (int m = 0; m < sensors; ++m) {
    OdometrySensor sensor(freeflyer_model(), s, 1000 + static_cast<std::uint64_t>(m));
    for (int k = 0; k <= samples; ++k) {
      sensor.sample(0.01 * k, x, y);
      if (k == samples / 4) var_quarter += sensor.bias().cwiseAbs2();
    }
    var_end += sensor.bias().cwiseAbs2();
    // Without white noise the sample is the true state moved by the bias.
    EXPECT_LT((tangent_error(y, x) - sensor.bias()).norm(), 1e-9);
  }
  var_quarter /= sensors;
  var_end /= sensors;
  const double walk[4] = {s.bias_walk_p, 0.0, s.bias_walk_theta, s.bias_walk_w};
  for (int i = 0; i < 12; ++i) {
    const double w = walk[i / 3];
    if (w == 0.0) {
      EXPECT_EQ(var_end[i], 0.0) << i;
      continue;
    }
    // E b(t)^2 = w^2 t; 300 draws: the sample variance is within ~25 % (3 sigma).
    EXPECT_NEAR(std::sqrt(var_end[i] / (w * w * 16.0)), 1.0, 0.15) << i;
    EXPECT_NEAR(std::sqrt(var_quarter[i] / (w * w * 4.0)), 1.0, 0.15) << i;
  }
}

TEST(OdometrySensor, IsDeterministicForAFixedSeed) {
  const SensorSettings s = problems::odometry_preset();
  OdometrySensor a(freeflyer_model(), s, 7), b(freeflyer_model(), s, 7), c(freeflyer_model(), s, 8);
  const Eigen::VectorXd x = some_state();
  Eigen::VectorXd ya(13), yb(13), yc(13);
  double same = 0.0, different = 0.0;
  for (int k = 0; k < 100; ++k) {
    a.sample(0.01 * k, x, ya);
    b.sample(0.01 * k, x, yb);
    c.sample(0.01 * k, x, yc);
    same = std::max(same, (ya - yb).norm());
    different = std::max(different, (ya - yc).norm());
  }
  EXPECT_EQ(same, 0.0);
  EXPECT_GT(different, 0.0);
}

TEST(ManifoldEkf, PredictionMatchesTheModelAndItsTangentJacobian) {
  const core::Model& model = freeflyer_model();
  const std::vector<double> p = shipped("step").model.parameters;
  const Eigen::VectorXd x = some_state();
  Eigen::VectorXd u(6);
  u << 0.3, -0.2, 0.1, 0.25, -0.15, 0.05;
  const double h = 0.01;
  const double eps = 1e-4;
  // A tiny P0 = eps^2 I and a negligible Q: P1 / eps^2 = F F'.
  ManifoldEkf ekf(model, Eigen::VectorXd::Constant(12, 1e-12), Eigen::VectorXd::Constant(12, 1.0));
  ekf.reset(x, Eigen::VectorXd::Constant(12, eps));
  ekf.predict(u, p, h);
  integrators::Rk4 rk4(model);
  Eigen::VectorXd x1(13);
  rk4.step(x, u, p, h, x1);
  EXPECT_LT((ekf.state() - x1).norm(), 1e-14);
  // F by central differences of Phi on the tangent space.
  const core::TangentSpace t(model);
  Eigen::MatrixXd F(12, 12);
  for (int j = 0; j < 12; ++j) {
    Eigen::VectorXd d = Eigen::VectorXd::Zero(12), xp(13), xm(13), yp(13), ym(13), dp(12), dm(12);
    d[j] = 1e-6;
    t.plus(x, d, xp);
    t.plus(x, -d, xm);
    rk4.step(xp, u, p, h, yp);
    rk4.step(xm, u, p, h, ym);
    t.minus(yp, x1, dp);
    t.minus(ym, x1, dm);
    F.col(j) = (dp - dm) / 2e-6;
  }
  const Eigen::MatrixXd expected = F * F.transpose();
  const Eigen::MatrixXd got = ekf.covariance() / (eps * eps);
  EXPECT_LT((got - expected).norm(), 1e-6 * expected.norm());
}

TEST(ManifoldEkf, CovarianceStaysSymmetricPositiveDefiniteAndNanIsRejected) {
  const core::Model& model = freeflyer_model();
  const std::vector<double> p = shipped("step").model.parameters;
  const SensorSettings s = problems::odometry_preset();
  OdometrySensor sensor(model, s, 3);
  ManifoldEkf ekf(model, Eigen::VectorXd::Constant(12, 0.02), sensor.sigma());
  Eigen::VectorXd x = some_state(), y(13), next(13);
  ekf.reset(x, sensor.sigma());
  integrators::Rk4 rk4(model);
  Eigen::VectorXd u = Eigen::VectorXd::Constant(6, 0.1);
  for (int k = 0; k < 2000; ++k) {
    rk4.step(x, u, p, 0.01, next);
    x = next;
    ekf.predict(u, p, 0.01);
    sensor.sample(0.01 * k, x, y);
    if (k % 97 == 5) {
      y[0] = std::numeric_limits<double>::quiet_NaN();
      const Eigen::VectorXd before = ekf.state();
      const Eigen::MatrixXd P = ekf.covariance();
      EXPECT_FALSE(ekf.update(y));
      EXPECT_EQ(ekf.state(), before);
      EXPECT_EQ(ekf.covariance(), P);
      continue;
    }
    ASSERT_TRUE(ekf.update(y));
    const Eigen::MatrixXd& P = ekf.covariance();
    ASSERT_TRUE(P.allFinite());
    ASSERT_LT((P - P.transpose()).norm(), 1e-15 * P.norm());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(P);
    ASSERT_GT(eig.eigenvalues().minCoeff(), 0.0) << k;
  }
  // Fusing 100 Hz samples, the position estimate is well inside the sample noise.
  EXPECT_LT(tangent_error(ekf.state(), x).head<3>().norm(), s.noise_p);
}

TEST(SensingChannel, DoesNotAllocateOnceRunning) {
  OCPLAB_SKIP_WITHOUT_ALLOCATION_COUNTING();
  const core::Model& model = freeflyer_model();
  const std::vector<double> p = shipped("step").model.parameters;
  SensorSettings s = problems::odometry_preset();
  s.delay_s = 0.02;
  SensingChannel channel(model, s, 5, 0.1);
  const Eigen::VectorXd x = some_state();
  Eigen::VectorXd u = Eigen::VectorXd::Constant(6, 0.1), out(13);
  channel.observe(0.0, x, false);
  channel.command(0.0, u);
  channel.estimate(0.0, p, out);
  long allocations = 0;
  for (int tick = 0; tick < 20; ++tick) {
    testing::AllocationScope scope;
    const double t = 0.1 * tick;
    for (int k = 1; k <= 10; ++k) channel.observe(t + 0.01 * k, x, k == 3);
    channel.command(t + 0.1 + 2e-5, u);
    channel.estimate(t + 0.1, p, out);
    allocations += scope.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(out.allFinite());
  EXPECT_EQ(channel.counters().rejected, 20);
}

// --- in flight ----------------------------------------------------------------------------

Scenario with_sensor(Scenario s, const SensorSettings& sensor) {
  s.simulation.noise_p = s.simulation.noise_v = s.simulation.noise_theta = s.simulation.noise_w = 0.0;
  s.simulation.sensor = sensor;
  return s;
}

TEST(Sensing, TheEkfEstimatesBetterThanTheRawSamples) {
  const ExperimentResult r = run_experiment(with_sensor(setpoint_run("step", 10.0), problems::odometry_preset()), {});
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  const ExperimentSummary& sm = r.summary;
  ASSERT_EQ(sm.estimate_errors.size(), sm.error_labels.size());
  for (const std::string& label : {std::string("p"), std::string("v"), std::string("att")}) {
    const auto i = static_cast<std::size_t>(
        std::find(sm.error_labels.begin(), sm.error_labels.end(), label) - sm.error_labels.begin());
    ASSERT_LT(i, sm.error_labels.size());
    SCOPED_TRACE(label);
    EXPECT_LT(sm.estimate_errors[i].rms, 0.7 * sm.sample_errors[i].rms);
    EXPECT_GT(sm.sample_errors[i].rms, 0.0);
  }
  EXPECT_EQ(r.sensing.samples, 1001);  // 10 s at 100 Hz, from the start to the last tick's end
  EXPECT_EQ(r.sensing.rejected, 0);
  EXPECT_EQ(sm.nonfinite_estimates, 0);
  // Records keep the true state: the tracking error is not the estimate's.
  EXPECT_GT(r.records.back().e_p, 0.0);
  EXPECT_NE(r.records.back().estimate_errors[0], r.records.back().e_p);
}

TEST(Sensing, WithoutAnEstimatorTheControllerGetsTheNewestSample) {
  SensorSettings s = problems::odometry_preset();
  s.estimator = SensorSettings::Estimator::none;
  s.delay_s = 0.03;
  const ExperimentResult r = run_experiment(with_sensor(setpoint_run("step", 3.0), s), {});
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  // From the fourth tick on a sample has come through the 30 ms delay line; before, the first one.
  for (std::size_t k = 1; k < r.records.size(); ++k) {
    const LoopRecord& rec = r.records[k];
    ASSERT_TRUE(rec.estimate_errors.allFinite()) << k;
    EXPECT_EQ(rec.estimate_errors, rec.sample_errors) << k;
  }
  EXPECT_TRUE(r.records.front().estimate_errors.allFinite());
  // Samples of the last period (10) and of the delay before it (3) never reached a tick.
  EXPECT_EQ(r.sensing.fused, r.sensing.samples - 13);
}

TEST(Sensing, ARateAndDelayUnrelatedToTheControlPeriodFly) {
  // 33 Hz samples fall between ticks of 10 Hz; 45 ms of latency spans several of them.
  SensorSettings s = problems::odometry_preset();
  s.rate_hz = 33.0;
  s.delay_s = 0.045;
  const ExperimentResult r = run_experiment(with_sensor(setpoint_run("step", 5.0), s), {});
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  EXPECT_EQ(r.sensing.samples, 166);  // t = k / 33 for k = 0..165 (<= 5 s)
  EXPECT_EQ(r.sensing.rejected, 0);
  EXPECT_EQ(r.summary.nonfinite_estimates, 0);
  const std::size_t p = 0;  // label p
  ASSERT_EQ(r.summary.error_labels[p], "p");
  EXPECT_LT(r.summary.estimate_errors[p].rms, r.summary.sample_errors[p].rms);
  EXPECT_LT(r.records.back().e_p, 0.05);
}

TEST(Sensing, IdealSamplesAtEveryTickAreTheExactState) {
  SensorSettings s;  // ideal, no estimator, 100 Hz, no delay
  Scenario plain = setpoint_run("step", 2.0);
  plain.simulation.delay = problems::DelayMode::zero;  // no wall-clock delay in the comparison
  const ExperimentResult with = run_experiment(with_sensor(plain, s), {});
  const ExperimentResult without = run_experiment(plain, {});
  ASSERT_TRUE(with.status.ok());
  ASSERT_TRUE(without.status.ok());
  ASSERT_EQ(with.records.size(), without.records.size());
  for (std::size_t k = 0; k < with.records.size(); ++k) {
    // Stopping at output points changes the integration by its tolerance only.
    EXPECT_LT((with.records[k].x - without.records[k].x).norm(), 1e-6) << k;
    EXPECT_LT(with.records[k].estimate_errors.maxCoeff(), 1e-6) << k;
  }
}

TEST(Sensing, ANanSampleIsSkippedByTheFilter) {
  Scenario s = with_sensor(setpoint_run("step", 4.0), problems::odometry_preset());
  ExperimentOptions o;
  Fault f;
  f.kind = Fault::Kind::nan_measurement;
  f.t_start = 1.0;
  f.t_end = 1.5;
  o.perturbation.faults = {f};
  const ExperimentResult r = run_experiment(s, {}, o);
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  EXPECT_EQ(r.sensing.rejected, 50);
  EXPECT_EQ(r.summary.nonfinite_estimates, 0);
  EXPECT_EQ(r.summary.non_optimal_steps, 0);  // the controller never saw the NaN
  int marked = 0;
  for (const LoopRecord& rec : r.records) marked += std::string(rec.fault) == "nan_measurement" ? 1 : 0;
  EXPECT_EQ(marked, 5);
}

TEST(Sensing, IsDeterministicForAFixedSeed) {
  Scenario s = with_sensor(setpoint_run("step", 2.0), problems::odometry_preset());
  s.simulation.delay = problems::DelayMode::zero;  // no wall-clock delay in the comparison
  const ExperimentResult a = run_experiment(s, {}), b = run_experiment(s, {});
  s.simulation.seed = 2;
  const ExperimentResult c = run_experiment(s, {});
  double same = 0.0, different = 0.0;
  for (std::size_t k = 0; k < a.records.size(); ++k) {
    same = std::max(same, (a.records[k].u - b.records[k].u).norm());
    different = std::max(different, (a.records[k].u - c.records[k].u).norm());
  }
  EXPECT_EQ(same, 0.0);
  EXPECT_GT(different, 0.0);
}

TEST(Sensing, APerturbationsNoiseIsNotAddedToASensor) {
  // A Monte Carlo run's measurement noise would conflict with the sensor: the sensor's own applies.
  Scenario s = with_sensor(setpoint_run("step", 2.0), problems::odometry_preset());
  s.simulation.delay = problems::DelayMode::zero;
  ExperimentOptions noisy;
  noisy.perturbation.noise = MeasurementNoise{1e-3, 1e-3, 1e-3, 1e-3};
  const ExperimentResult a = run_experiment(s, {}, noisy), b = run_experiment(s, {});
  ASSERT_TRUE(a.status.ok()) << a.status.message;
  ASSERT_EQ(a.records.size(), b.records.size());
  for (std::size_t k = 0; k < a.records.size(); ++k) EXPECT_EQ(a.records[k].u, b.records[k].u) << k;
}

TEST(Sensing, ShippedConfigurationsFlyWithTheOdometryPreset) {
  struct Case {
    std::string scenario;
    double p_max;  // the largest true position error over the 8 s run (the 0.3 m step included)
  };
  for (const Case& c : {Case{"step", 0.31}, Case{"step_payload", 0.31}, Case{"unmodelled_payload", 0.4},
                        Case{"formation_transport", 0.31}, Case{"planar_slalom", 0.31}}) {
    SCOPED_TRACE(c.scenario);
    const ExperimentResult r = run_experiment(with_sensor(setpoint_run(c.scenario, 8.0), problems::odometry_preset()), {});
    ASSERT_TRUE(r.status.ok()) << r.status.message;
    EXPECT_LT(r.summary.error("p").max, c.p_max);
    EXPECT_LT(r.records.back().e_p, 0.05);
    EXPECT_EQ(r.summary.nonfinite_estimates, 0);
    EXPECT_GT(r.sensing.fused, 0);
  }
}

TEST(Sensing, SamplingStopsThePlantWithoutRestartingIt) {
  namespace fr = problems::freeflyer;
  const Scenario s = shipped("step");
  const std::vector<double> rpm(6, 3000.0);
  sim::Plant once = sim::Plant::from_assembly(fr::configuration_by_name("single"), sim::State13(s.initial_state));
  sim::Plant sampled = sim::Plant::from_assembly(fr::configuration_by_name("single"), sim::State13(s.initial_state));
  for (sim::Plant* p : {&once, &sampled}) p->set_commands("cobot1", rpm);
  ASSERT_TRUE(once.advance(0.1).ok());
  // Held to the period's end, CVODE steps past the outputs and interpolates there: hardly
  // more steps than one advance.  Held only to each output: it stops there.
  sim::Plant stopped = sim::Plant::from_assembly(fr::configuration_by_name("single"), sim::State13(s.initial_state));
  stopped.set_commands("cobot1", rpm);
  for (int k = 0; k < 9; ++k) {
    ASSERT_TRUE(sampled.advance_to_output(0.01, 0.1 - 0.01 * k).ok());
    ASSERT_TRUE(stopped.advance_to_output(0.01, 0.01).ok());
  }
  ASSERT_TRUE(sampled.advance(0.01).ok());
  ASSERT_TRUE(stopped.advance(0.01).ok());
  for (const sim::Plant* p : {&sampled, &stopped}) {
    EXPECT_EQ(p->counters().restarts, once.counters().restarts);
    EXPECT_LT((p->measure("cobot1", true) - once.measure("cobot1", true)).norm(), 1e-8);
  }
  EXPECT_LE(sampled.counters().steps, once.counters().steps + 2);
  EXPECT_GT(stopped.counters().steps, sampled.counters().steps);
}

TEST(Sensing, OutputsOnlyWithASensor) {
  const Scenario plain = setpoint_run("step", 1.0);
  const ExperimentResult a = run_experiment(plain, {});
  const std::string csv = steps_csv(plain, a);
  EXPECT_EQ(csv.find("est_err_"), std::string::npos);
  EXPECT_FALSE(summary_json(plain, a, nullptr).contains("sensing"));
  const Scenario sensed = with_sensor(plain, problems::odometry_preset());
  const ExperimentResult b = run_experiment(sensed, {});
  const std::string header = steps_csv(sensed, b).substr(0, steps_csv(sensed, b).find('\n'));
  for (const char* column : {"est_err_p", "est_err_att", "meas_err_p", "meas_err_w"}) {
    EXPECT_NE(header.find(column), std::string::npos) << column;
  }
  // The sensed file starts with the plain file's columns.
  EXPECT_EQ(header.substr(0, csv.find('\n')), csv.substr(0, csv.find('\n')));
  const nlohmann::json j = summary_json(sensed, b, nullptr)["sensing"];
  EXPECT_EQ(j["model"], "odometry");
  EXPECT_EQ(j["estimator"], "ekf");
  EXPECT_GT(j["estimate_error"]["p_rms"].get<double>(), 0.0);
  EXPECT_EQ(j["samples"].get<long>(), 101);
}

// --- bad input ----------------------------------------------------------------------------

std::string step_yaml() {
  std::ifstream in(problems::resolve_scenario("step"));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The step scenario with `simulation:` given `extra` lines (indented under it).
std::string with_simulation(const std::string& extra) {
  std::string y = step_yaml();
  const std::size_t at = y.find("\nsimulation:");
  EXPECT_NE(at, std::string::npos);
  const std::size_t eol = y.find('\n', at + 1);
  return y.substr(0, eol + 1) + extra + y.substr(eol + 1);
}

TEST(Sensing, BadSettingsNameTheField) {
  struct Case {
    std::string yaml;
    std::string field;
  };
  const Case cases[] = {
      {"  sensor: {model: odometry, noise_p: -1}\n", "simulation.sensor.noise_p"},
      {"  sensor: {model: odometry, rate_hz: 0}\n", "simulation.sensor.rate_hz"},
      {"  sensor: {rate_hz: 20000}\n", "simulation.sensor.rate_hz"},
      {"  sensor: {delay_s: -0.1}\n", "simulation.sensor.delay_s"},
      {"  sensor: {bias_walk_w: .nan}\n", "simulation.sensor.bias_walk_w"},
      {"  sensor: {model: gps}\n", "simulation.sensor.model"},
      {"  sensor: {estimator: ukf}\n", "simulation.sensor.estimator"},
      {"  sensor: {ekf_q_v: 0}\n", "simulation.sensor.ekf_q_v"},
      {"  sensor: {rate: 100}\n", "simulation.sensor.rate"},
      {"  sensor: {model: odometry}\n  noise: {p: 0.01}\n", "simulation.sensor"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.yaml);
    try {
      (void)problems::load_scenario_from_string(with_simulation(c.yaml), "bad");
      ADD_FAILURE() << "accepted";
    } catch (const core::ValidationError& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
  }
  // The odometry preset, then the keys given; written out and read back the same.
  const Scenario s = problems::load_scenario_from_string(with_simulation("  sensor: {model: odometry, rate_hz: 50}\n"), "ok");
  ASSERT_TRUE(s.simulation.sensor.has_value());
  EXPECT_EQ(s.simulation.sensor->rate_hz, 50.0);
  EXPECT_EQ(s.simulation.sensor->noise_p, problems::odometry_preset().noise_p);
  EXPECT_EQ(s.simulation.sensor->estimator, SensorSettings::Estimator::ekf);
  const Scenario back = problems::load_scenario_from_string(problems::scenario_yaml(s), "back");
  EXPECT_EQ(problems::sensor_table().canonical(*back.simulation.sensor), problems::sensor_table().canonical(*s.simulation.sensor));
}

TEST(Sensing, TheLoopRejectsASensorWithNoiseAndBadValues) {
  namespace fr = problems::freeflyer;
  const Scenario s = shipped("step");
  sim::Plant plant = sim::Plant::from_assembly(fr::configuration_by_name("single"), sim::State13(s.initial_state));
  ClosedLoopOptions o;
  o.sensor = problems::odometry_preset();
  o.noise.p = 0.01;
  try {
    ClosedLoop loop(plant, o);
    ADD_FAILURE();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "noise");
  }
  o.noise = {};
  o.sensor->rate_hz = -5.0;
  try {
    ClosedLoop loop(plant, o);
    ADD_FAILURE();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "sensor.rate_hz");
  }
}

}  // namespace
}  // namespace ocplab::control
