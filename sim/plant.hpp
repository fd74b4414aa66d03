#pragma once
// The high-fidelity plant: rigid bodies (vehicles and payloads) driven by rotor
// speeds in rpm with RotorS-style rotor aerodynamics (problems/freeflyer/rotor_aero.hpp),
// rotor speed limits and first-order motor lag, integrated by CVODE.  No gravity.
//
// Bodies are grouped into rigid clusters.  Each cluster integrates the 13-state of
// its CoM, x = [p (world), v (world), q ([w x y z], world <- cluster axes),
// w (cluster axes)], plus the rotor speeds [rpm] of each of its vehicles whose
// motor lag is on.  attach() joins two bodies (and their clusters) rigidly,
// conserving linear and angular momentum; detach() removes a body's joints and
// splits the cluster along the rigid velocity field (momentum kept exactly).
//
// One CVODE instance per cluster: clusters do not interact, so integrating them
// apart is exact; a command change of one vehicle then restarts only its
// cluster's BDF history, attach/detach rebuild only the clusters involved, and the
// dense Newton solves stay small (sum of n_k^3 instead of (sum n_k)^3).
//
// Units: SI; rotor speeds and commands in rpm.  Cluster ids (0..num_clusters()-1)
// are valid until the next attach()/detach().  Input errors throw
// core::ValidationError naming the field; integration failures come back as
// core::Status from advance() (the plant is then left at its state before the call).
#include <Eigen/Core>
#include <memory>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/status.hpp"
#include "integrators/cvode.hpp"
#include "problems/freeflyer/assembly.hpp"
#include "problems/freeflyer/rotor_aero.hpp"
#include "sim/system.hpp"

namespace ocplab::sim {

namespace detail {
struct Cluster;
}

using State13 = Eigen::Matrix<double, 13, 1>;

/// One free body: its CoM state (body axes = the body's own axes).  body.position
/// and body.rotation are ignored.  A free body needs a positive-definite inertia.
struct PlantBody {
  problems::freeflyer::Body body;
  State13 state = State13::Zero();
  std::vector<problems::freeflyer::RotorAero> aero;  // vehicles: empty = rotor_aero_for(design), or one entry
};

/// A rigid cluster given as an assembly (bodies placed about its CoM, assembly
/// axes = cluster axes) and the 13-state of its CoM.
struct PlantCluster {
  problems::freeflyer::RigidAssembly assembly;
  State13 state = State13::Zero();
  std::vector<problems::freeflyer::RotorAero> aero;  // parallel to assembly.vehicles; empty = defaults
};

struct PlantOptions {
  integrators::CvodeOptions cvode;
  // Cluster quaternions are renormalized whenever their CVODE restarts (a command change,
  // a topology change, a lag switch), and a quaternion whose norm is off by more than 1e-9
  // after an advance() restarts its cluster for that (the norm drifts by CVODE's local
  // errors only: q' = q (x) [0, w] / 2 keeps it).
  bool renormalize_quaternions = true;
  // Restart CVODE where a vehicle's commands change.  The right-hand side stays continuous
  // there (the rotor speeds follow the motor lag's exact solution from their values, only
  // their rate jumps), so CVODE can also step on with its history and let its error
  // control see the kink (false; bench_plant measures both).
  bool restart_on_command = true;
  bool is_valid(std::string* error) const;
};

struct ClusterAcceleration {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();   // CoM acceleration, world [m/s^2]
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();  // dw/dt, cluster axes [rad/s^2]
};

class Plant final : public System {
 public:
  /// Clusters as given (errors name "clusters[k]...").
  explicit Plant(std::vector<PlantCluster> clusters, const PlantOptions& options = {});
  /// Every body free (errors name "bodies[i]..." and "initial_state[<name>]...").
  static Plant from_bodies(std::vector<PlantBody> bodies, const PlantOptions& options = {});
  /// One rigid cluster (all bodies mutually joined).
  static Plant from_assembly(const problems::freeflyer::RigidAssembly& assembly, const State13& state,
                             std::vector<problems::freeflyer::RotorAero> aero = {}, const PlantOptions& options = {});

  Plant(Plant&&) noexcept;
  Plant& operator=(Plant&&) noexcept;
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;
  ~Plant() override;

  // --- inputs -------------------------------------------------------------------
  /// Rotor commands [rpm] of one vehicle, clamped to +-max_rpm of its design.
  void set_commands(const std::string& vehicle, std::span<const double> rpm);
  /// All commands, vehicles in vehicle_names() order (num_inputs() values).
  void set_commands(std::span<const double> rpm);
  /// Sets the commands and the current rotor speeds (an instant spin-up).
  void set_rotor_speeds_rpm(const std::string& vehicle, std::span<const double> rpm);
  /// External force and torque (world axes) on a body, applied at its CoM; held until changed.
  void set_disturbance(const std::string& body, const Eigen::Vector3d& force, const Eigen::Vector3d& torque);

  /// Integrates every cluster by dt >= 0 [s].  On failure the state and time stay as before.
  core::Status advance(double dt) override { return advance(dt, true); }
  /// System::advance_to_output: no renormalization, so no restart at the output point.
  core::Status advance_to_output(double dt, double hold) override { return advance(dt, false, hold); }
  [[nodiscard]] double time() const override { return time_; }
  [[nodiscard]] PlantCounters counters() const override { return counters_; }

  // --- the System view (control/): points are bodies, actuators are vehicles -----
  [[nodiscard]] std::vector<std::string> points() const override { return body_names(); }
  /// whole: the CoM state of the body's cluster (cluster axes), else body_state(point).
  [[nodiscard]] Eigen::VectorXd measure(const std::string& point, bool whole) const override;
  [[nodiscard]] std::vector<std::string> actuators() const override { return vehicle_names(); }
  [[nodiscard]] int actuator_inputs(const std::string& vehicle) const override;
  /// Rotor forces [N], converted to rpm commands by the vehicle's lambda_rpm (set_commands).
  void apply(const std::string& vehicle, std::span<const double> force) override;

  // --- topology -----------------------------------------------------------------
  /// Rigidly joins a and b where they are now.  The merged cluster keeps the axes
  /// of a's cluster; v = total momentum / total mass, w from the angular momentum
  /// about the new CoM.  Already in one cluster: only the joint is recorded.
  void attach(const std::string& a, const std::string& b);
  /// Removes every joint of the body; its cluster splits into connected parts, each
  /// moving with the old rigid velocity field.  A part of one body takes that
  /// body's axes; a larger part keeps the old cluster axes.
  void detach(const std::string& body);

  // --- observation --------------------------------------------------------------
  [[nodiscard]] std::vector<std::string> body_names() const;
  [[nodiscard]] std::vector<std::string> vehicle_names() const;  // set_commands(all) order
  [[nodiscard]] int num_inputs() const;
  [[nodiscard]] std::vector<double> commands(const std::string& vehicle) const;
  [[nodiscard]] std::vector<double> rotor_speeds_rpm(const std::string& vehicle) const;
  /// The 13-state of a body's CoM; q and w refer to that body's own axes.
  [[nodiscard]] State13 body_state(const std::string& body) const;
  [[nodiscard]] int cluster_of(const std::string& body) const;
  [[nodiscard]] int num_clusters() const { return static_cast<int>(clusters_.size()); }
  [[nodiscard]] std::vector<std::string> cluster_members(int cluster) const;
  /// The 13-state of the cluster's CoM (cluster axes).
  [[nodiscard]] State13 cluster_state(int cluster) const;
  /// Mass, CoM (origin), inertia (about the CoM, cluster axes) and vehicle mounts.
  [[nodiscard]] const problems::freeflyer::RigidAssembly& cluster_assembly(int cluster) const;
  /// The full state derivative of the cluster at the current state and commands.
  [[nodiscard]] Eigen::VectorXd cluster_derivative(int cluster) const;
  /// The acceleration of the cluster containing `body`, from the plant's own RHS.
  [[nodiscard]] ClusterAcceleration acceleration(const std::string& body) const;
  /// A vehicle's rotor wrench at the current state, about its cluster's CoM, cluster axes.
  [[nodiscard]] problems::freeflyer::RotorWrench rotor_wrench(const std::string& vehicle) const;
  [[nodiscard]] Eigen::Vector3d linear_momentum() const;   // [kg m/s], world
  [[nodiscard]] Eigen::Vector3d angular_momentum() const;  // [kg m^2/s], about the world origin, world axes
  [[nodiscard]] double kinetic_energy() const;             // [J]
  /// Shaft energy of every rotor since the plant was built [J]: each advance() adds
  /// the closed-form integral of the shaft power over its interval (rotor_shaft_energy:
  /// the motor lag's exponential speed under the held command), so the figure is exact
  /// for the plant's rotor model whatever the tick; kept across attach/detach.
  [[nodiscard]] double shaft_energy_J() const override;
  [[nodiscard]] double shaft_energy_J(const std::string& vehicle) const;
  /// The current shaft power of every rotor [W] (rotor_shaft_power at the rotor speeds).
  [[nodiscard]] double shaft_power_W() const;

 private:
  /// Integrates by dt; renormalize: check the quaternions' drift after it (PlantOptions).
  /// hold > dt: CVODE may step up to hold past now (the commands are held; an output point).
  core::Status advance(double dt, bool renormalize, double hold = 0.0);
  struct BodyRecord;
  struct MemberMotion;
  Plant(const PlantOptions& options, int /*private tag*/);
  void add_cluster(const std::string& prefix, PlantCluster cluster);
  int body_index(const std::string& name, const std::string& field) const;
  int vehicle_slot(int body, const std::string& field) const;  // index in its cluster's vehicles
  std::vector<MemberMotion> member_motions(const detail::Cluster& c) const;
  std::unique_ptr<detail::Cluster> merge(const std::vector<MemberMotion>& members, const Eigen::Vector3d& frame_p,
                                         const Eigen::Vector4d& frame_q) const;
  std::unique_ptr<detail::Cluster> make_cluster(std::vector<int> members,
                                                problems::freeflyer::RigidAssembly assembly,
                                                const State13& x13) const;
  void sync_speeds();
  void reindex();
  void count(detail::Cluster& c);  // adds the cluster's new CVODE counts to counters_
  void restart(detail::Cluster& c, double t);  // CVODE from (t, c.x) with a fresh history
  void refresh_loads(detail::Cluster& c) const;
  void store_commands(int body, std::span<const double> rpm, const std::string& field);

  PlantOptions options_;
  PlantCounters counters_;
  std::vector<BodyRecord> bodies_;
  std::vector<std::unique_ptr<detail::Cluster>> clusters_;
  std::set<std::pair<int, int>> joints_;  // (i, j) with i < j, body indices
  double time_ = 0.0;
  std::vector<std::vector<double>> saved_;  // advance() rollback buffer
  std::vector<double> rpm_;                 // apply() scratch
};

}  // namespace ocplab::sim
