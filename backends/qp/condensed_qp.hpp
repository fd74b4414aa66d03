#pragma once
// Full condensing (the thesis's scheme, ACADO's default), kept as the baseline
// of the structured solver.  The states are eliminated with the dynamics,
//
//   x_k = G_k x0 + sum_{j<k} H_kj u_j + c_k,   H_kj = A_{k-1} ... A_{j+1} B_j,
//
// leaving a dense QP in U = [u_0; ...; u_{N-1}]: an (N nu) x (N nu) Hessian of
// N^2 blocks, its gradient, the input bounds as boxes on U and every state bound
// and general row with a finite bound as a dense row on U.  That QP is written
// as a one-stage OcpQp (nx = {0, 0}, nu = {N nu, 0}, ng = {rows, 0}) and solved
// by a StructuredIpm, whose Riccati recursion on one stage is a dense Cholesky
// factorization.  The dense solution is expanded back: x by forward simulation,
// the dynamics multipliers pi_k by the adjoint recursion of the stationarity
// conditions in x, the bound and row multipliers mapped one to one (same sign
// convention, lam >= 0).
//
// Cost per solve:
//   condensing  O(N^2 nx^2 nu)   (the H_kj, the Hessian by backward sweeps per
//                                 column block, the dense state rows)
//   each interior point iteration  O((N nu)^3) for the dense factorization plus
//                                 O(m (N nu)^2) for the m dense rows' C^T W C,
// against O(N (nx + nu)^3) per iteration for the structured solver: condensing
// pays off only for short horizons with nu << nx.
//
// Dense rows: bounds may change between solves, so setup() reserves room for a
// row per state component of stages 1..N and every general row
// (N nx + sum_k ng_k); each solve fills rows for the components and rows with
// at least one finite bound and pads the rest with zero rows without bounds
// (the padding costs flops in the inner solver, not correctness).
//
// Soft rows: a soft input bound stays a soft box of U, a soft state bound or
// general row a soft dense row (emitted even without a finite bound, so that every
// soft row has its dense row); the inner solver prices the slacks and they are
// mapped back one to one.
//
// Accuracy: the tolerance applies to the dense QP.  The inner solver scales its
// stationarity test by the dense gradient, which accumulates the free response
// over the horizon and is typically 10-30x larger than the stage-wise q, r, so
// at equal tolerance the stage-wise stationarity residual of the expanded
// solution is looser by that factor (the expansion itself is exact: the
// stage-wise residuals equal the dense ones to rounding).
//
// setup() requires the same nx at every stage and the same nu at stages
// 0..N-1 and allocates everything; solve() does not allocate.
#include <vector>

#include "backends/qp/ocp_qp.hpp"
#include "backends/qp/structured_ipm.hpp"

namespace ocplab::qp {

class CondensedQp final : public QpSolver {
 public:
  explicit CondensedQp(QpSolverOptions options = {});
  [[nodiscard]] const char* name() const override { return "condensed"; }
  /// Throws core::ValidationError ("qp.dims.nx[k]", "qp.dims.nu[k]") when the
  /// stage dimensions are not uniform.
  void setup(const OcpQpDims& dims) override;
  /// Statistics: status and iterations of the inner dense solve; objective and
  /// KKT residuals of the expanded solution on the original stage-wise QP.
  /// Without setup() for qp.dims, sets up first (allocates).
  QpStats solve(const OcpQp& qp, OcpQpSolution& sol, bool warm_start = false) override;
  [[nodiscard]] const QpSolverOptions& options() const { return inner_.options(); }
  void set_options(const QpSolverOptions& options) { inner_.set_options(options); }

  /// The dense QP of the last solve (for tests and diagnostics).
  [[nodiscard]] const OcpQp& dense_qp() const { return dense_; }
  /// Its solution by the inner solver.
  [[nodiscard]] const OcpQpSolution& dense_solution() const { return dense_sol_; }
  /// Rows of the dense QP filled by the last solve (the rest is padding).
  [[nodiscard]] int dense_rows_used() const { return rows_used_; }

 private:
  enum class RowKind : unsigned char { state, general };
  struct RowSource {
    RowKind kind = RowKind::state;
    int stage = 0;
    int index = 0;
  };
  void condense(const OcpQp& qp);
  void build_rows(const OcpQp& qp);
  void warm_start_dense(const OcpQpSolution& sol);
  void expand(const OcpQp& qp, OcpQpSolution& sol);

  StructuredIpm inner_;
  OcpQpDims dims_;
  bool ready_ = false;
  int n_ = 0, nx_ = 0, nu_ = 0, nU_ = 0;
  int rows_used_ = 0;
  OcpQp dense_;
  OcpQpSolution dense_sol_;
  Eigen::MatrixXd gamma_;             // (N + 1) nx x N nu: block (k, j) = H_kj, zero for j >= k
  std::vector<Eigen::VectorXd> xf_;   // the free response G_k x0 + c_k
  Eigen::VectorXd lambda_, lambda_next_;  // adjoint of the gradient sweep
  Eigen::MatrixXd y_, y_next_;        // nx x nu: Hessian column sweep
  std::vector<RowSource> rows_;       // capacity N nx + sum ng
  /// The source (stage, index into idxs) of every dense soft row, in dense order.
  struct SoftSource {
    int stage = 0;
    int j = 0;
  };
  std::vector<SoftSource> soft_;
  Eigen::VectorXd gtmp_;              // max ng: general-row multiplier differences
  Eigen::VectorXd rowtmp_;            // N nu: one dense general row
};

}  // namespace ocplab::qp
