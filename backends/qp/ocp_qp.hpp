#pragma once
// The stage-wise QP that one SQP / real-time iteration produces (the "OCP QP" of
// HPIPM and acados), with N stages of dynamics and N + 1 stages of cost:
//
//   minimize  sum_{k=0}^{N} 1/2 [x;u]^T [Q S^T; S R] [x;u] + q^T x + r^T u
//   subject to x_0 = x0 (given),
//              x_{k+1} = A_k x_k + B_k u_k + b_k            k = 0..N-1
//              lbx_k <= x_k <= ubx_k                         k = 1..N
//              lbu_k <= u_k <= ubu_k                         k = 0..N-1
//              lg_k <= C_k x_k + D_k u_k <= ug_k             k = 0..N
//
// Soft rows (acados' idxs, zl, zu, Zl, Zu): any of a stage's rows -- state bound i
// (row i), input bound i (row nx + i), general row i (row nx + nu + i) -- may be
// soft.  Its bounds then hold up to slacks sl, su >= 0,
//              lb - sl <= v <= ub + su,
// priced  zl sl + 1/2 Zl sl^2 + zu su + 1/2 Zu su^2  (L1 and L2 weights >= 0).  With
// zl, zu above the hard QP's multipliers (exact penalty) the soft QP returns the hard
// QP's solution whenever that is feasible, and otherwise the least violation.
//
// Stage N has no input (nu_N = 0).  Dimensions may differ per stage.  Infinite
// bounds (+-inf) mean "unbounded"; lower = upper is an equality.  Every matrix is
// sized by the constructor (or resize()); solvers never allocate.
#include <Eigen/Core>
#include <chrono>
#include <limits>
#include <string>
#include <vector>

#include "core/status.hpp"

namespace ocplab::qp {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

struct OcpQpDims {
  std::vector<int> nx;  // N + 1 entries
  std::vector<int> nu;  // N + 1 entries (nu[N] = 0)
  std::vector<int> ng;  // N + 1 entries: general constraint rows per stage
  std::vector<int> ns;  // N + 1 entries: soft rows per stage (empty: none anywhere)
  [[nodiscard]] int horizon() const { return static_cast<int>(nx.size()) - 1; }
  /// Soft rows of stage k (0 when ns is empty).
  [[nodiscard]] int soft(int k) const { return ns.empty() ? 0 : ns[static_cast<std::size_t>(k)]; }
  /// Same nx, nu at every stage; ng general rows at stages 1..N (ng0 at stage 0).
  static OcpQpDims uniform(int horizon, int nx, int nu, int ng = 0, int ng0 = 0);
  /// Throws core::ValidationError naming the offending entry.
  void validate() const;
  bool operator==(const OcpQpDims&) const = default;
};

struct OcpQp {
  OcpQp() = default;
  explicit OcpQp(const OcpQpDims& dims) { resize(dims); }
  /// Sizes every block (zero matrices, infinite bounds); allocates.
  void resize(const OcpQpDims& dims);
  [[nodiscard]] int horizon() const { return dims.horizon(); }

  OcpQpDims dims;
  Eigen::VectorXd x0;
  std::vector<Eigen::MatrixXd> A, B;   // k < N
  std::vector<Eigen::VectorXd> b;      // k < N
  std::vector<Eigen::MatrixXd> Q, S, R;  // S is nu x nx
  std::vector<Eigen::VectorXd> q, r;
  std::vector<Eigen::VectorXd> lbx, ubx;  // ignored at k = 0 (x_0 is given)
  std::vector<Eigen::VectorXd> lbu, ubu;
  std::vector<Eigen::MatrixXd> C, D;  // ng x nx, ng x nu
  std::vector<Eigen::VectorXd> lg, ug;
  /// Soft rows per stage (ns entries each): row indices into [x bounds; u bounds;
  /// general rows] (strictly increasing; no state row at stage 0), and their weights.
  std::vector<std::vector<int>> idxs;
  std::vector<Eigen::VectorXd> zl, zu, Zl, Zu;

  /// The soft rows' layout and weights are consistent; "" or the reason naming the
  /// entry ("idxs[3][1]: row 14 out of range (stage has 12 rows)").
  [[nodiscard]] std::string soft_rows_error() const;
};

/// Primal and dual solution.  Multipliers of inequalities are >= 0; the
/// Lagrangian is  f + sum pi_k^T (A x + B u + b - x_{k+1})
///                  + lam_ub^T (v - ub) + lam_lb^T (lb - v)  for every bounded v.
struct OcpQpSolution {
  OcpQpSolution() = default;
  explicit OcpQpSolution(const OcpQpDims& dims) { resize(dims); }
  void resize(const OcpQpDims& dims);

  std::vector<Eigen::VectorXd> x, u;
  std::vector<Eigen::VectorXd> pi;  // k < N, size nx[k+1]
  std::vector<Eigen::VectorXd> lam_lbx, lam_ubx, lam_lbu, lam_ubu, lam_lg, lam_ug;
  /// Slacks of the soft rows (ns per stage, >= 0) and the multipliers of sl, su >= 0.
  std::vector<Eigen::VectorXd> sl, su, lam_sl, lam_su;
};

/// The first-order optimality residuals of a candidate solution (infinity norms).
/// With soft rows the Lagrangian has  lam_lb (lb - sl - v) + lam_ub (v - ub - su)
/// - lam_sl sl - lam_su su  and the slacks' stationarity, bounds and complementarity count.
struct KktResiduals {
  double stationarity = 0.0;    // gradient of the Lagrangian w.r.t. x_1..x_N, u_0..u_{N-1} (and the slacks)
  double equality = 0.0;        // dynamics
  double inequality = 0.0;      // bound and constraint violation (max(0, .))
  double complementarity = 0.0; // max |lam * slack|, and negative multipliers
  [[nodiscard]] double max() const;
};

/// Residuals of (qp, sol); never allocates.  Values are relative to nothing:
/// absolute, in the units of the QP.
KktResiduals kkt_residuals(const OcpQp& qp, const OcpQpSolution& sol);
/// The size a stationarity residual compares with: max(1, |q|, |r|) (inf-norms
/// over all stages), the QP's gradients; multipliers and rounding errors scale
/// with it.  The fast path's KKT check is relative to it and the interior point
/// method's tolerances are floored by it, so that a cost in other units (weights
/// x 1e6) neither leaves the fast path nor hits the iteration limit.  Never allocates.
double kkt_scale(const OcpQp& qp);
/// Bounds and multipliers of row r of stage k (indexed as OcpQp::idxs: x bounds,
/// then u bounds, then general rows).
struct RowSides {
  double lb = -kInf, ub = kInf;
  double lam_lb = 0.0, lam_ub = 0.0;
};
RowSides row_sides(const OcpQp& qp, const OcpQpSolution& sol, int k, int r);

/// The QP objective at sol (the slacks' prices included).
double objective(const OcpQp& qp, const OcpQpSolution& sol);
/// True when every entry of the QP data is finite (bounds may be +-inf, not NaN).
bool all_finite(const OcpQp& qp);

struct QpSolverOptions {
  int max_iterations = 50;
  // Absolute (inf-norm); the structured solver floors stationarity and
  // complementarity at 1e-12 and 1e-14 of kkt_scale (what rounding lets it reach).
  double tolerance = 1e-10;                 // stationarity, dynamics and slack residuals
  double complementarity_tolerance = 1e-9;  // max_i s_i lam_i; the centering never aims below a tenth of it
  [[nodiscard]] bool is_valid(std::string* error) const;
};

/// What a QP solve returns (no strings: solvers do not allocate).
struct QpStats {
  core::StatusCode status = core::StatusCode::success;  // success | max_iterations | qp_infeasible |
                                                       // qp_numerical_failure | nan_detected | timeout
  int iterations = 0;
  double objective = 0.0;
  KktResiduals kkt;
  const char* message = "";
};

/// The interface of every QP solver.  setup() sizes the workspace (allocates);
/// solve() does not allocate when dims are those of setup().
class QpSolver {
 public:
  using Clock = std::chrono::steady_clock;
  virtual ~QpSolver() = default;
  [[nodiscard]] virtual const char* name() const = 0;
  virtual void setup(const OcpQpDims& dims) = 0;
  /// Solves qp into sol (sized by the caller to qp.dims).  With warm_start, sol
  /// holds a guess (used by solvers that can).  A solve still running at the
  /// deadline stops with status timeout.
  virtual QpStats solve(const OcpQp& qp, OcpQpSolution& sol, bool warm_start = false) = 0;
  /// Solves from now on stop at `deadline` (Clock::time_point::max(): never, the default).
  void set_deadline(Clock::time_point deadline) { deadline_ = deadline; }
  [[nodiscard]] Clock::time_point deadline() const { return deadline_; }

 protected:
  [[nodiscard]] bool past_deadline() const { return deadline_ != Clock::time_point::max() && Clock::now() >= deadline_; }
  Clock::time_point deadline_ = Clock::time_point::max();
};

}  // namespace ocplab::qp
