#include "tests/support/qp_samples.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace ocplab::testing {
namespace {

class Draw {
 public:
  explicit Draw(unsigned seed) : gen_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen_); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  // Explicit loops: the draw order is fixed (column by column).
  Eigen::MatrixXd matrix(Eigen::Index rows, Eigen::Index cols, double scale) {
    Eigen::MatrixXd m(rows, cols);
    for (Eigen::Index c = 0; c < cols; ++c) {
      for (Eigen::Index r = 0; r < rows; ++r) m(r, c) = scale * uniform(-1.0, 1.0);
    }
    return m;
  }
  Eigen::VectorXd vector(Eigen::Index n, double scale) { return matrix(n, 1, scale); }

 private:
  std::mt19937 gen_;
};

std::size_t at(int k) { return static_cast<std::size_t>(k); }

/// Bounds around the reference value v: finite with probability `fraction`.
void bound_around(Draw& draw, const Eigen::VectorXd& v, double fraction, bool two_sided, Eigen::VectorXd& lb,
                  Eigen::VectorXd& ub) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const bool bounded = draw.chance(fraction);
    const double lo_margin = draw.uniform(0.1, 1.0);
    const double hi_margin = draw.uniform(0.1, 1.0);
    const bool lower_side = draw.chance(0.5);
    lb[i] = -qp::kInf;
    ub[i] = qp::kInf;
    if (!bounded) continue;
    if (two_sided || lower_side) lb[i] = v[i] - lo_margin;
    if (two_sided || !lower_side) ub[i] = v[i] + hi_margin;
  }
}

}  // namespace

qp::OcpQp random_feasible_qp(const qp::OcpQpDims& dims, unsigned seed, const RandomQpOptions& opt) {
  qp::OcpQp qp(dims);
  Draw draw(seed);
  const int n = dims.horizon();

  // Dynamics and the reference trajectory.
  std::vector<Eigen::VectorXd> xbar(at(n + 1)), ubar(at(n + 1)), xt(at(n + 1)), ut(at(n + 1));
  qp.x0 = draw.vector(dims.nx[0], 1.0);
  xbar[0] = xt[0] = qp.x0;
  for (int k = 0; k <= n; ++k) {
    const std::size_t s = at(k);
    const int nu = dims.nu[s];
    ubar[s] = draw.vector(nu, 1.0);
    // The target input of the unconstrained minimizer: the reference plus an
    // offset larger than the bound margins.
    ut[s] = ubar[s] + draw.vector(nu, opt.active ? 2.5 : 0.0);
    if (k == n) break;
    const int nx = dims.nx[s], nx1 = dims.nx[s + 1];
    const double a_scale = 0.3 / std::sqrt(static_cast<double>(std::max(nx, 1)));
    qp.A[s] = draw.matrix(nx1, nx, a_scale);
    for (int i = 0; i < std::min(nx, nx1); ++i) qp.A[s](i, i) += 1.0;
    qp.B[s] = draw.matrix(nx1, nu, 1.0);
    qp.b[s] = draw.vector(nx1, 0.1);
    xbar[s + 1] = qp.A[s] * xbar[s] + qp.B[s] * ubar[s] + qp.b[s];
    xt[s + 1] = qp.A[s] * xt[s] + qp.B[s] * ut[s] + qp.b[s];
  }

  for (int k = 0; k <= n; ++k) {
    const std::size_t s = at(k);
    const int nx = dims.nx[s], nu = dims.nu[s], ng = dims.ng[s], nz = nx + nu;
    // Stage Hessian W W^T / nz + 0.1 I: symmetric positive definite.
    const Eigen::MatrixXd w = draw.matrix(nz, nz, 1.0);
    Eigen::MatrixXd h = w * w.transpose() / static_cast<double>(std::max(nz, 1));
    h.diagonal().array() += 0.1;
    qp.Q[s] = h.topLeftCorner(nx, nx);
    qp.S[s] = h.bottomLeftCorner(nu, nx);
    qp.R[s] = h.bottomRightCorner(nu, nu);
    // Gradients: the stage cost is stationary at the target (xt, ut), so the
    // target (a dynamically feasible trajectory) is the unconstrained minimizer.
    qp.q[s] = -(qp.Q[s] * xt[s] + qp.S[s].transpose() * ut[s]);
    qp.r[s] = -(qp.S[s] * xt[s] + qp.R[s] * ut[s]);

    if (k > 0) bound_around(draw, xbar[s], opt.bound_fraction, opt.two_sided, qp.lbx[s], qp.ubx[s]);
    bound_around(draw, ubar[s], opt.bound_fraction, opt.two_sided, qp.lbu[s], qp.ubu[s]);

    qp.C[s] = draw.matrix(ng, nx, 1.0);
    qp.D[s] = draw.matrix(ng, nu, 1.0);
    const Eigen::VectorXd g = qp.C[s] * xbar[s] + qp.D[s] * ubar[s];
    for (int i = 0; i < ng; ++i) {
      const bool equality = draw.chance(opt.equality_fraction);
      const double lo_margin = draw.uniform(0.1, 1.0);
      const double hi_margin = draw.uniform(0.1, 1.0);
      const double side = draw.uniform(0.0, 1.0);
      if (equality) {
        qp.lg[s][i] = qp.ug[s][i] = g[i];
        continue;
      }
      // Two-sided, or one side chosen at random.
      const bool lower = opt.two_sided ? true : side < 0.5;
      const bool upper = opt.two_sided ? true : side >= 0.5;
      qp.lg[s][i] = lower ? g[i] - lo_margin : -qp::kInf;
      qp.ug[s][i] = upper ? g[i] + hi_margin : qp::kInf;
    }
  }
  return qp;
}

}  // namespace ocplab::testing
