// Model family "car": the kinematic car (bicycle model: rear axle at the reference
// point, front wheel steered, no slip), for the parallel-park benchmark.  References:
// J.-P. Laumond (ed.), "Robot Motion Planning and Control", LNCIS 229, Springer 1998,
// ch. 1 (the car-like robot and its nonholonomic constraint); the parallel park as a
// trajectory-optimization benchmark: T. A. Howell, B. E. Jackson, Z. Manchester, "ALTRO: A
// Fast Solver for Constrained Trajectory Optimization", IROS 2019, Sec. V.
//
//   model:
//     family: car
//     wheelbase: 1.0          # L [m], rear to front axle, > 0 (default 1.0)
//     clearance_radius: 0.6   # circle about the rear axle enclosing the body [m], >= 0 (default 0.6)
//
// State x = [px, py, yaw]: rear-axle position [m] in the plane, heading [rad] from the
// x axis.  Input u = [speed, steer]: rear-axle speed [m/s] (signed: reversing allowed) and
// front-wheel steering angle [rad] (|steer| < pi/2, bound it tighter in the scenario).
//
// Dynamics (no slip at either wheel):
//   px' = speed cos(yaw),  py' = speed sin(yaw),  yaw' = speed tan(steer) / L.
// Parameter layout p = [L].
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/validation.hpp"
#include "problems/model_family.hpp"

namespace ocplab::problems {
namespace car {
namespace {

class CarModel : public core::ModelBase<CarModel> {
 public:
  [[nodiscard]] std::string name() const override { return "car"; }
  [[nodiscard]] int nx() const override { return 3; }
  [[nodiscard]] int nu() const override { return 2; }
  [[nodiscard]] int np() const override { return 1; }
  [[nodiscard]] std::vector<core::StateGroup> state_groups() const override {
    using core::GroupKind;
    return {{"p", 0, 2, GroupKind::vector}, {"yaw", 2, 1, GroupKind::angle}};
  }
  [[nodiscard]] std::vector<std::string> state_names() const override { return {"px", "py", "yaw"}; }
  [[nodiscard]] std::vector<std::string> input_names() const override { return {"speed", "steer"}; }

  void validate_parameters(std::span<const double> p) const override {
    Model::validate_parameters(p);
    core::require_positive("parameters.wheelbase", p[0]);
  }

  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> p, std::span<T> xdot) const {
    using std::cos;
    using std::sin;
    xdot[0] = u[0] * cos(x[2]);
    xdot[1] = u[0] * sin(x[2]);
    xdot[2] = u[0] * sin(u[1]) / cos(u[1]) * (1.0 / p[0]);
  }
};

class CarFamily : public ModelFamily {
 public:
  std::string name() const override { return "car"; }
  std::string description() const override {
    return "kinematic car, bicycle model (px, py, yaw; speed and steering angle; parallel park)";
  }

  ModelSetup build(const io::YamlReader& section) const override {
    const double wheelbase =
        read_family_scalar(section, "wheelbase", 1.0, [](double v) { return v > 0.0; }, "must be positive");
    const double clearance = read_family_scalar(
        section, "clearance_radius", 0.6, [](double v) { return v >= 0.0; }, "must be non-negative");
    section.reject_unknown_keys();
    ModelSetup setup;
    setup.model = std::make_shared<CarModel>();
    setup.parameters = {wheelbase};
    setup.clearance_radius = clearance;
    setup.properties = {{"wheelbase", wheelbase}, {"clearance_radius", clearance}};
    return setup;
  }
};

}  // namespace
}  // namespace car

void register_model_family_car() { register_model_family(std::make_shared<car::CarFamily>()); }

}  // namespace ocplab::problems
