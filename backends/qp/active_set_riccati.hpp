#pragma once
// The Riccati recursion of the stage-wise QP with a given active set: every
// active bound or row is an equality  v = beta,  where v is x_k[i], u_k[i] or
// row i of C_k x_k + D_k u_k.  Rows that do not involve u_k (state bounds,
// state-only path constraints) are carried one stage back through the dynamics,
//   C A_{k-1} x_{k-1} + C B_{k-1} u_{k-1} = beta - C b_{k-1},
// and eliminated there together with that stage's own input rows: u = K x + k
// minimizes the stage's Q-function on the stacked rows (a Schur complement with
// the input Hessian).  When the stacked rows outnumber the inputs or lose rank,
// a column-pivoted QR of their input part splits them: the range part is
// eliminated here, the rest (rows on x_k alone) is carried one stage further
// back; rows that reach x_0 become conditions on it, checked by forward().
// A row derived that way is carried through at most kMaxDerivations rank
// reductions: beyond, it is dropped with multiplier 0 (dropped_rows() counts
// them).  This is what makes degenerate active sets factorizable: with every
// input of a stretch of stages at a bound, a state row active there is implied
// by the fixed inputs, and carrying it to x_0 would stack one Krylov row per
// stage (p, v, a, ... of the row), numerically dependent long before x_0.  A
// dropped row is an inequality again: the caller checks it is met.
// factorize() returns false only when the workspace is exceeded or a reduced
// Hessian is not positive definite.  Everything depends on the QP and the active set only, not on
// x_0: after factorize(), forward(x0) is one sweep of matrix-vector products,
// and multipliers() recovers the equality multipliers from stationarity.
// Nothing allocates after setup().
#include <Eigen/Core>
#include <Eigen/QR>
#include <vector>

#include "backends/qp/ocp_qp.hpp"

namespace ocplab::qp {

enum class RowKind : unsigned char { x, u, g };

struct ActiveRow {
  RowKind kind = RowKind::u;
  int index = 0;
  double value = 0.0;  // v = value
};

/// A row priced instead of constrained: hess/2 v^2 + grad v added to the stage
/// cost (a soft row whose slack is positive: its exact penalty is smooth there).
struct PenaltyRow {
  RowKind kind = RowKind::x;
  int index = 0;
  double hess = 0.0;  // >= 0
  double grad = 0.0;
};

class ActiveSetRiccati {
 public:
  void setup(const OcpQpDims& dims);
  /// The active rows of stage k (state rows at k = 0 are ignored: x_0 is given).
  void clear();
  bool add(int k, const ActiveRow& row);  // false when the stage's capacity is exhausted
  bool add_penalty(int k, const PenaltyRow& row);  // false when the stage's capacity is exhausted
  [[nodiscard]] int rows(int k) const { return count_[static_cast<std::size_t>(k)]; }
  [[nodiscard]] const ActiveRow& row(int k, int i) const {
    return rows_[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)];
  }

  /// Backward recursion on qp with the active rows (matrices and vectors).
  bool factorize(const OcpQp& qp);
  /// x_0 = x0 and the sweep; pi_k = P_{k+1} x_{k+1} + p_{k+1} + (state rows at k+1)^T nu.
  /// False when x0 violates a condition that rows carried back to x_0 impose
  /// (the active set does not fit this x0; the sweep is then not a solution).
  bool forward(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0, OcpQpSolution& sol);
  /// The multipliers again, from the sweep's primal solution by exact stationarity:
  /// pi_{k-1} from the stationarity in x_k (the adjoint recursion on the QP's data),
  /// the stacked rows' multipliers from the one in u_k (weighted least squares with
  /// the factorization's Schur complement), the fixed inputs' from the rest.
  /// forward() takes pi from P_{k+1} x_{k+1} + p_{k+1}, whose rounding grows along
  /// long chains of carried-back rows (a stationarity residual of 1e-6 at N = 200 on
  /// the obstacle); this pass costs a few matrix-vector products per stage.  False
  /// (nothing changed) when a stage was rank-reduced: derived rows' multipliers
  /// belong to earlier stages.
  bool refine_multipliers(const OcpQp& qp, OcpQpSolution& sol);
  /// The multiplier nu of active row i of stage k after forward(): the Lagrangian
  /// term is nu (v - value), so a lower bound has lam_lb = -nu, an upper lam_ub = nu.
  [[nodiscard]] double multiplier(int k, int i) const {
    return nu_[static_cast<std::size_t>(k)][i];
  }
  /// Derived rows dropped by the last factorize() (see above); 0 unless the active set is degenerate.
  [[nodiscard]] int dropped_rows() const { return dropped_; }
  static constexpr int kMaxDerivations = 2;

 private:
  struct Stage {
    // Stacked rows eliminated with this stage's inputs: own rows with an input
    // part, then every state row of stage k+1 carried back.  Mu u + Mx x = m.
    Eigen::MatrixXd mx, mu;  // capacity x nx, capacity x nu
    Eigen::VectorXd m;
    int stacked = 0;              // rows stacked
    int eliminated = 0;           // rows eliminated by the inputs (= stacked unless degenerate)
    bool degenerate = false;      // the stacked rows were rank-reduced by a QR
    std::vector<int> own_index;   // stacked row -> active row of this stage (-1: from k+1)
    std::vector<int> next_index;  // stacked row -> state row of stage k+1 (-1: own)
    // State-only rows of this stage, carried to k-1: cs x = gs.  Original active
    // rows (state_index >= 0) and rows derived from a rank-deficient stack
    // (state_index = -1, row derived_t of the second QR); srnu are their multipliers.
    Eigen::MatrixXd cs;
    Eigen::VectorXd gs, srnu;
    std::vector<int> state_index, derived_t;
    std::vector<int> depth;  // rank reductions a state row went through (0: an original row)
    int state_rows = 0;
    // Rank reduction of a degenerate stack: Q^T [Mu Mx m] with Mu P = Q R.
    // Its input-free rows are reduced again on x_k: Q2^T [X m] with X P2 = Q2 R2.
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr, qr2;
    Eigen::MatrixXd aug, aug2;
    Eigen::VectorXd nut, nut2, ws, ws2;  // transformed multipliers (capacity), Householder workspaces
    int rank = 0;                             // rank of the stacked input part
    // Inputs on their bounds (null-space elimination): fixed[i] is the active row
    // fixing input i (-1: free), at fixed_value[i]; mu0 the stacked rows' input
    // part before the fixed columns were moved to the right-hand side; Huxm, hum
    // the Q-function of the free inputs; gfix the forward sweep's stationarity.
    std::vector<int> fixed;
    int nfixed = 0;
    Eigen::VectorXd fixed_value, hum, gfix;
    Eigen::MatrixXd mu0, Huxm;
    // Factorization: u = K x + k, eliminated-row multipliers nu = Nx x + nv.
    Eigen::MatrixXd P, K, Hux, Huu, L, PA, PB, W, Sc, Nx, T;
    Eigen::VectorXd p, kv, nv, hu, t1;
  };
  OcpQpDims dims_;
  std::vector<Stage> st_;
  std::vector<std::vector<ActiveRow>> rows_;
  std::vector<int> count_;
  std::vector<std::vector<PenaltyRow>> penalties_;
  std::vector<int> penalty_count_;
  /// The penalty rows of stage k added to its Q-function blocks (any may be null).
  void add_penalties(const OcpQp& qp, int k, Eigen::MatrixXd* hxx, Eigen::MatrixXd* hux, Eigen::MatrixXd* huu,
                     Eigen::VectorXd* hx, Eigen::VectorXd* hu) const;
  /// The penalty rows' gradient at (x, u) added to gx[0, nx) and gu[0, nu) (either may be null; u null: x rows only).
  void add_penalty_gradient(const OcpQp& qp, int k, const Eigen::VectorXd& x, const Eigen::VectorXd* u, double* gx,
                            double* gu) const;
  std::vector<Eigen::VectorXd> nu_;
  Eigen::VectorXd gu_;
  Eigen::VectorXd base_, g0_, t0_;  // refine_multipliers(): pi_k before the state rows, the input gradient, Schur rhs
  int dropped_ = 0;
  const OcpQpSolution* sweep_ = nullptr;  // forward()'s solution, for stacked_multipliers
  /// forward(): the multipliers of stage k's stacked rows (and of the state rows of k+1 they carry).
  void stacked_multipliers(int k);
  /// Stage k's stacked-row multipliers (nut) to their rows: nu_ of stage k and the state rows of k+1.
  void scatter_stacked(int k);
  /// The fixed inputs' multipliers of stage k from g (the input gradient without the
  /// rows' terms; Mu0^T nut is added to it): nu = -g on each fixed input.
  void fixed_multipliers(int k, Eigen::Ref<Eigen::VectorXd> g);
};

}  // namespace ocplab::qp
