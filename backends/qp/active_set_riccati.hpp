#pragma once
// The Riccati recursion of the stage-wise QP with a given active set: every
// active bound or row is an equality  v = beta,  where v is x_k[i], u_k[i] or
// row i of C_k x_k + D_k u_k.  Rows that do not involve u_k (state bounds,
// state-only path constraints) are carried one stage back through the dynamics,
//   C A_{k-1} x_{k-1} + C B_{k-1} u_{k-1} = beta - C b_{k-1},
// and eliminated there together with that stage's own input rows: u = K x + k
// is the minimizer over the null space of the stacked input rows (a QR of their
// transpose).  When the stacked rows lose rank (more active constraints than
// inputs can satisfy) factorize() returns false and the caller solves the QP
// otherwise.  Everything depends on the QP and the active set only, not on
// x_0: after factorize(), forward(x0) is one sweep of matrix-vector products,
// and multipliers() recovers the equality multipliers from stationarity.
// Nothing allocates after setup().
#include <Eigen/Core>
#include <vector>

#include "backends/qp/ocp_qp.hpp"

namespace ocplab::qp {

enum class RowKind : unsigned char { x, u, g };

struct ActiveRow {
  RowKind kind = RowKind::u;
  int index = 0;
  double value = 0.0;  // v = value
};

class ActiveSetRiccati {
 public:
  void setup(const OcpQpDims& dims);
  /// The active rows of stage k (state rows at k = 0 are ignored: x_0 is given).
  void clear();
  bool add(int k, const ActiveRow& row);  // false when the stage's capacity is exhausted
  [[nodiscard]] int rows(int k) const { return count_[static_cast<std::size_t>(k)]; }
  [[nodiscard]] const ActiveRow& row(int k, int i) const {
    return rows_[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)];
  }

  /// Backward recursion on qp with the active rows (matrices and vectors).
  bool factorize(const OcpQp& qp);
  /// x_0 = x0 and the sweep; pi_k = P_{k+1} x_{k+1} + p_{k+1} + (state rows at k+1)^T nu.
  void forward(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0, OcpQpSolution& sol);
  /// The multiplier nu of active row i of stage k after forward(): the Lagrangian
  /// term is nu (v - value), so a lower bound has lam_lb = -nu, an upper lam_ub = nu.
  [[nodiscard]] double multiplier(int k, int i) const {
    return nu_[static_cast<std::size_t>(k)][i];
  }

 private:
  struct Stage {
    // Stacked rows eliminated with this stage's inputs: own rows with an input
    // part, then the state rows of stage k+1 carried back.  Mu u + Mx x = m.
    Eigen::MatrixXd mx, mu;  // capacity nu x nx, nu x nu
    Eigen::VectorXd m;
    int stacked = 0;
    std::vector<int> own_index;   // stacked row -> active row of this stage (-1: from k+1)
    std::vector<int> next_index;  // stacked row -> active row of stage k+1 (-1: own)
    // State-only rows of this stage (carried to k-1): cs x = gs.
    Eigen::MatrixXd cs;
    Eigen::VectorXd gs;
    std::vector<int> state_index;
    int state_rows = 0;
    // Factorization: u = K x + k, stacked multipliers nu = Nx x + nv.
    Eigen::MatrixXd P, K, Hux, Huu, L, PA, PB, W, Sc, Nx, T;
    Eigen::VectorXd p, kv, nv, hu, t1;
  };
  OcpQpDims dims_;
  std::vector<Stage> st_;
  std::vector<std::vector<ActiveRow>> rows_;
  std::vector<int> count_;
  std::vector<Eigen::VectorXd> nu_;
  Eigen::VectorXd gu_;
};

}  // namespace ocplab::qp
