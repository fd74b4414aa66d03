// `ocplab attitude-errors`: the data of the thesis's Appendix A figures (error against
// rotation angle, Figs. A.1 and A.2) and of their gradients, computed by the NMPC's
// own residuals (core::TrackingResidual with each controller.attitude_error) and
// their AD Jacobians.  `ocplab report DIR` draws them (docs/attitude.md).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <sstream>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "control/run_files.hpp"
#include "core/costs.hpp"
#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace ocplab::apps {
namespace {

/// A model of the attitude alone (x = q, no input): the residuals need only its groups.
class AttitudeOnly : public core::ModelBase<AttitudeOnly> {
 public:
  std::string name() const override { return "attitude"; }
  int nx() const override { return 4; }
  int nu() const override { return 0; }
  int np() const override { return 0; }
  std::vector<core::StateGroup> state_groups() const override { return {{"q", 0, 4, core::GroupKind::quaternion}}; }
  template <class T>
  void eval(std::span<const T> /*x*/, std::span<const T> /*u*/, std::span<const double> /*p*/,
            std::span<T> xdot) const {
    for (int i = 0; i < 4; ++i) xdot[i] = T(0.0);
  }
};

}  // namespace

int run_attitude_errors(const AttitudeErrorsArgs& args) {
  return run_guarded([&] {
    if (!(args.step_deg > 0.0) || !(args.step_deg <= 90.0)) {
      throw core::ValidationError("--step", "must be in (0, 90] degrees");
    }
    const std::vector<core::AttitudeResidual> kinds = {core::AttitudeResidual::dtheta, core::AttitudeResidual::psi,
                                                       core::AttitudeResidual::e_R, core::AttitudeResidual::log};
    const AttitudeOnly model;
    // The thesis's sweep: an error of angle a in [0, 360] degrees about an axis in pitch and yaw.
    const core::Vec3<double> axis{0.0, std::numbers::sqrt2 / 2.0, std::numbers::sqrt2 / 2.0};
    const core::Quat<double> ref{1.0, 0.0, 0.0, 0.0};
    std::ostringstream csv;
    csv.precision(12);
    csv << "angle_deg";
    for (const core::AttitudeResidual k : kinds) {
      const std::string n = problems::attitude_residual_table().name(k);
      csv << "," << n << "_x," << n << "_y," << n << "_z," << n << "_norm," << n << "_cost," << n << "_dcost";
    }
    csv << ",psi,e_R_matrix_x,e_R_matrix_y,e_R_matrix_z\n";
    const Eigen::VectorXd u(0);
    const std::vector<double> data = {ref[0], ref[1], ref[2], ref[3]};
    const int n = static_cast<int>(std::lround(360.0 / args.step_deg));
    for (int i = 0; i <= n; ++i) {
      const double deg = std::min(360.0, i * args.step_deg);
      const double a = deg * std::numbers::pi / 180.0;
      const core::Quat<double> q = core::quat_plus(ref, core::Vec3<double>{a * axis[0], a * axis[1], a * axis[2]});
      const Eigen::Vector4d x(q[0], q[1], q[2], q[3]);
      // dq/da = q (x) [0, axis / 2] (q = ref (x) exp(a axis)).
      const core::Quat<double> dq4 = core::quat_multiply(q, core::Quat<double>{0.0, axis[0] / 2, axis[1] / 2, axis[2] / 2});
      const Eigen::Vector4d dq(dq4[0], dq4[1], dq4[2], dq4[3]);
      csv << deg;
      for (const core::AttitudeResidual k : kinds) {
        const core::TrackingResidual r(model, {{"q", 1.0, k}});
        Eigen::VectorXd out(3);
        Eigen::MatrixXd jx(3, 4), ju(3, 0);
        r.jacobian(x, u, data, out, jx, ju);
        // The cost r^T r and its derivative along the sweep, 2 r^T J dq/da.
        const double dcost = 2.0 * out.dot(jx * dq);
        csv << "," << out[0] << "," << out[1] << "," << out[2] << "," << out.norm() << "," << out.squaredNorm() << ","
            << dcost;
      }
      const core::Mat3<double> rm = core::rotation_matrix(q), rr = core::rotation_matrix(ref);
      const core::Vec3<double> er = core::attitude_error_eR(rm, rr);  // eq. A.14 (corrected), NaN at 180 degrees
      csv << "," << core::attitude_error_psi(rm, rr) << "," << er[0] << "," << er[1] << "," << er[2] << "\n";
    }
    control::make_directory(args.out);
    const std::string path = (std::filesystem::path(args.out) / "attitude_errors.csv").string();
    control::write_file_atomically(path, csv.str());
    std::cout << "wrote " << path << " (" << n + 1 << " angles; `ocplab report " << args.out << "` draws it)\n";
    return 0;
  });
}

void register_attitude_errors_command(CLI::App& app) {
  add_command(app, "attitude-errors",
              "The attitude errors of controller.attitude_error against the rotation angle, with their costs' "
              "gradients (thesis App. A)",
              run_attitude_errors, [](CLI::App& cmd, AttitudeErrorsArgs& args) {
                cmd.add_option("--out", args.out, "Output directory")->capture_default_str();
                cmd.add_option("--step", args.step_deg, "Angle step [deg]")->capture_default_str();
              });
}

}  // namespace ocplab::apps
