#pragma once
// Primal-dual interior point method (Mehrotra predictor-corrector) on the
// stage-wise QP: each iteration factorizes the barrier-augmented LQ problem
// once with the Riccati recursion and solves it twice, so an iteration costs
// O(N (nx + nu)^3) -- linear in the horizon.  Box bounds on x and u add to the
// diagonal; general rows add C^T W C, C^T W D, D^T W D.  Bounds or rows with
// lower == upper (equalities) are rejected with invalid_input: a barrier has no
// interior there (they would need the active-set Riccati's equality rows).
//
// Soft rows (OcpQp::idxs): a soft side is s = sigma (v - bound) + xi >= 0 with its
// slack xi >= 0 (multiplier eta) priced z xi + Z/2 xi^2.  The Newton step
// eliminates (dxi, deta) row by row, as HPIPM does: the row's barrier weight
// lam/s becomes w (Z + eta/xi) / (Z + eta/xi + w) and its right-hand side changes,
// so the Riccati recursion and its cost per iteration are those of the hard QP.
#include <vector>

#include "backends/qp/ocp_qp.hpp"
#include "backends/qp/riccati.hpp"

namespace ocplab::qp {

class StructuredIpm final : public QpSolver {
 public:
  explicit StructuredIpm(QpSolverOptions options = {});
  [[nodiscard]] const char* name() const override { return "structured"; }
  void setup(const OcpQpDims& dims) override;
  QpStats solve(const OcpQp& qp, OcpQpSolution& sol, bool warm_start = false) override;
  [[nodiscard]] const QpSolverOptions& options() const { return options_; }
  void set_options(const QpSolverOptions& options);
  /// Whether solve() evaluates the final KKT residuals and objective into its
  /// stats (callers that check another problem's KKT, as the condensed solver, skip it).
  void set_report_kkt(bool report) { report_kkt_ = report; }

 private:
  // One-sided inequality s = sigma (v - bound) >= 0, where v is x[index],
  // u[index] or row `index` of C x + D u.
  enum class Kind : unsigned char { x, u, g };
  struct Stage {
    std::vector<Kind> kind;
    std::vector<int> index;
    std::vector<double> sigma, bound;
    Eigen::VectorXd s, lam, ds, dlam, rs, rc, w;  // per constraint
    // Soft sides: the soft row's index in idxs (-1: hard), price z xi + zz/2 xi^2,
    // slack xi >= 0 with multiplier eta, their residuals and the eliminated step's
    // denominator dd and right-hand side gg (build_newton -> recover_steps).
    std::vector<int> soft;
    Eigen::VectorXd z, zz, xi, eta, dxi, deta, rxi, rcxi, dd, gg;
    Eigen::VectorXd gv;                           // C x + D u (ng)
    Eigen::VectorXd gw, gr;                       // per general row: summed weight and rhs
    Eigen::MatrixXd wc, wd;                       // diag(gw) C, diag(gw) D
    int m = 0;
  };
  void collect_constraints(const OcpQp& qp);
  void initialize(const OcpQp& qp, OcpQpSolution& sol, bool warm_start);
  [[nodiscard]] double residuals(const OcpQp& qp, const OcpQpSolution& sol);
  void build_newton(const OcpQp& qp, double sigma_mu, bool corrector);
  void recover_steps(const OcpQp& qp);
  [[nodiscard]] double max_step() const;
  void write_multipliers(OcpQpSolution& sol) const;

  QpSolverOptions options_;
  OcpQpDims dims_;
  Riccati riccati_;
  std::vector<Stage> stages_;
  // Residuals and steps per stage.
  std::vector<Eigen::VectorXd> rdx_, rdu_, rp_, dx_, du_, dpi_;
  bool report_kkt_ = true;
  Eigen::VectorXd zero_x0_;  // the step of the given x_0
  int total_m_ = 0;
  int total_soft_ = 0;  // soft sides (complementarity pairs xi * eta)
};

}  // namespace ocplab::qp
