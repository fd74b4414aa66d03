#include "backends/qp/riccati.hpp"

#include <Eigen/Cholesky>
#include <algorithm>

#include "core/dense_kernels.hpp"
#include <cmath>

namespace ocplab::qp {
namespace {
std::size_t idx(int k) { return static_cast<std::size_t>(k); }
}  // namespace

void Riccati::setup(const OcpQpDims& dims) {
  dims.validate();
  dims_ = dims;
  const int n = dims.horizon();
  const std::size_t stages = idx(n + 1);
  for (auto* v : {&Q, &S, &R, &P_, &K_, &Hux_, &Huu_, &L_, &PA_, &PB_}) v->resize(stages);
  for (auto* v : {&q, &r, &b, &p_, &k_}) v->resize(stages);
  int max_dim = 0;
  for (int k = 0; k <= n; ++k) {
    const int nx = dims.nx[idx(k)], nu = dims.nu[idx(k)];
    const int nx1 = k < n ? dims.nx[idx(k + 1)] : 0;
    max_dim = std::max({max_dim, nx, nu});
    Q[idx(k)] = Eigen::MatrixXd::Zero(nx, nx);
    S[idx(k)] = Eigen::MatrixXd::Zero(nu, nx);
    R[idx(k)] = Eigen::MatrixXd::Zero(nu, nu);
    q[idx(k)] = Eigen::VectorXd::Zero(nx);
    r[idx(k)] = Eigen::VectorXd::Zero(nu);
    b[idx(k)] = Eigen::VectorXd::Zero(nx1);
    P_[idx(k)] = Eigen::MatrixXd::Zero(nx, nx);
    p_[idx(k)] = Eigen::VectorXd::Zero(nx);
    K_[idx(k)] = Eigen::MatrixXd::Zero(nu, nx);
    k_[idx(k)] = Eigen::VectorXd::Zero(nu);
    Hux_[idx(k)] = Eigen::MatrixXd::Zero(nu, nx);
    Huu_[idx(k)] = Eigen::MatrixXd::Zero(nu, nu);
    L_[idx(k)] = Eigen::MatrixXd::Zero(nu, nu);
    PA_[idx(k)] = Eigen::MatrixXd::Zero(nx1, nx);
    PB_[idx(k)] = Eigen::MatrixXd::Zero(nx1, nu);
  }
  t1_ = Eigen::VectorXd::Zero(max_dim);
  t2_ = Eigen::VectorXd::Zero(max_dim);
  hu_ = Eigen::VectorXd::Zero(max_dim);
}

bool Riccati::factorize(const OcpQp& qp) {
  const int n = dims_.horizon();
  P_[idx(n)] = Q[idx(n)];
  for (int k = n - 1; k >= 0; --k) {
    const std::size_t s = idx(k);
    const Eigen::MatrixXd& P1 = P_[s + 1];
    const Eigen::MatrixXd& A = qp.A[s];
    const Eigen::MatrixXd& B = qp.B[s];
    // (Products through core::gemm_*: fixed-size kernels for the 6 / 12 shapes.)
    core::gemm_nn(PA_[s], P1, A, false);
    core::gemm_nn(PB_[s], P1, B, false);
    Eigen::MatrixXd& Huu = Huu_[s];
    Eigen::MatrixXd& Hux = Hux_[s];
    Huu = R[s];
    core::gemm_tn(Huu, B, PB_[s], true);
    Hux = S[s];
    core::gemm_tn(Hux, B, PA_[s], true);
    Eigen::MatrixXd& L = L_[s];
    Eigen::MatrixXd& K = K_[s];
    K = -Hux;
    // Rounding in the Schur complements (barrier weights far apart in scale) can
    // make a positive definite input Hessian fail the Cholesky test: retry with a
    // growing diagonal shift before giving up.
    bool factored = false;
    for (int attempt = 0; attempt < 5 && !factored; ++attempt) {
      L = Huu;
      if (attempt > 0) {
        const double shift = 1e-10 * std::pow(100.0, attempt - 1) * std::max(1.0, Huu.diagonal().cwiseAbs().maxCoeff());
        L.diagonal().array() += shift;
      }
      Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(L);
      factored = llt.info() == Eigen::Success;
    }
    if (!factored) return false;
    core::cholesky_solve_in_place(L, K);  // (nothing for a stage without states: the condensed QP's dense layout)
    // P_k = Q + A^T P A + Hux^T K  (K is the minimizer's gain).
    Eigen::MatrixXd& P = P_[s];
    if (P.size() > 0) {
      P = Q[s];
      core::gemm_tn(P, A, PA_[s], true);
      core::gemm_tn(P, Hux, K, true);
      core::symmetrize(P);
    }
  }
  return true;
}

void Riccati::backward_vectors(const OcpQp& qp) {
  const int n = dims_.horizon();
  p_[idx(n)] = q[idx(n)];
  for (int k = n - 1; k >= 0; --k) {
    const std::size_t s = idx(k);
    const int nx1 = dims_.nx[s + 1], nu = dims_.nu[s];
    // t1 = p_{k+1} + P_{k+1} b_k
    auto t1 = t1_.head(nx1);
    t1 = p_[s + 1];
    core::gemv_n(t1, P_[s + 1], b[s], true);
    // hu = r + B^T t1; k = -Huu^{-1} hu with the factor held in L_[s]'s lower triangle.
    auto hu = hu_.head(nu);
    hu = r[s];
    core::gemv_t(hu, qp.B[s], t1, true);
    Eigen::VectorXd& kk = k_[s];
    kk = -hu;
    const Eigen::MatrixXd& factor = L_[s];
    core::cholesky_solve_in_place(factor, kk);
    // p_k = q + A^T t1 + Hux^T k
    Eigen::VectorXd& p = p_[s];
    if (p.size() > 0) {
      p = q[s];
      core::gemv_t(p, qp.A[s], t1, true);
      core::gemv_t(p, Hux_[s], kk, true);
    }
  }
}

void Riccati::forward(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0, std::vector<Eigen::VectorXd>& x,
                      std::vector<Eigen::VectorXd>& u, std::vector<Eigen::VectorXd>* pi) const {
  const int n = dims_.horizon();
  x[0] = x0;
  for (int k = 0; k < n; ++k) {
    const std::size_t s = idx(k);
    u[s] = k_[s];
    core::gemv_n(u[s], K_[s], x[s], true);
    x[s + 1] = b[s];
    core::gemv_n(x[s + 1], qp.A[s], x[s], true);
    core::gemv_n(x[s + 1], qp.B[s], u[s], true);
    if (pi != nullptr) {
      (*pi)[s] = p_[s + 1];
      core::gemv_n((*pi)[s], P_[s + 1], x[s + 1], true);
    }
  }
}

void Riccati::first_input(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> u0) const {
  u0 = k_[0];
  u0.noalias() += K_[0] * x0;
}

}  // namespace ocplab::qp
