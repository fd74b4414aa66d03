#include "core/derivative_check.hpp"

#include <cmath>
#include <sstream>

#include "core/manifold.hpp"

namespace ocplab::core {

std::string DerivativeCheckResult::report() const {
  std::ostringstream os;
  os.precision(6);
  os << (ok ? "ok" : "MISMATCH") << ": max scaled error " << max_error;
  if (row >= 0) os << " at (" << row << ", " << col << "): analytic " << analytic << ", finite difference " << numeric;
  return os.str();
}

DerivativeCheckResult check_jacobian(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                     const Eigen::VectorXd& x, const Eigen::MatrixXd& jacobian_tangent,
                                     std::span<const int> quaternion_offsets,
                                     const DerivativeCheckOptions& options) {
  DerivativeCheckResult result;
  const Eigen::Index ndx = x.size() - static_cast<Eigen::Index>(quaternion_offsets.size());
  for (Eigen::Index k = 0; k < ndx; ++k) {
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(ndx);
    dx[k] = options.step;
    const Eigen::VectorXd fp = f(state_plus(x, dx, quaternion_offsets));
    const Eigen::VectorXd fm = f(state_plus(x, -dx, quaternion_offsets));
    const Eigen::VectorXd column = (fp - fm) / (2.0 * options.step);
    for (Eigen::Index r = 0; r < column.size(); ++r) {
      const double a = jacobian_tangent(r, k);
      const double b = column[r];
      const double err = std::isfinite(a) && std::isfinite(b)
                             ? std::abs(a - b) / std::max(std::abs(b), options.scale)
                             : INFINITY;
      if (err > result.max_error || (!std::isfinite(err) && result.ok)) {
        result.max_error = err;
        result.row = static_cast<int>(r);
        result.col = static_cast<int>(k);
        result.analytic = a;
        result.numeric = b;
      }
      if (!(err <= options.tolerance)) result.ok = false;
    }
  }
  return result;
}

DerivativeCheckResult check_model_jacobian(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                           std::span<const double> p, const DerivativeCheckOptions& options) {
  const int nx = model.nx();
  const int nu = model.nu();
  Eigen::VectorXd xdot(nx);
  Eigen::MatrixXd fx(nx, nx);
  Eigen::MatrixXd fu(nx, nu);
  model.jacobian(x, u, p, xdot, fx, fu);
  const std::vector<int> quats = model.quaternion_offsets();

  // Joint input z = [x; u]: the quaternion offsets are unchanged since u comes last.
  Eigen::VectorXd z(nx + nu);
  z << x, u;
  Eigen::MatrixXd jz(nx, model.ndx() + nu);
  jz << fx * tangent_basis(x, quats), fu;
  auto f = [&](const Eigen::VectorXd& zz) {
    Eigen::VectorXd out(nx);
    model.evaluate(zz.head(nx), zz.tail(nu), p, out);
    return out;
  };
  return check_jacobian(f, z, jz, quats, options);
}

}  // namespace ocplab::core
