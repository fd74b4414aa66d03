#include "integrators/rk4.hpp"

#include <stdexcept>

#include "core/ad_chunk.hpp"
#include "core/quaternion.hpp"
#include "core/validation.hpp"

namespace ocplab::integrators {

bool Rk4Options::is_valid(std::string* error) const {
  if (substeps < 1) {
    if (error) *error = "substeps: must be at least 1 (got " + std::to_string(substeps) + ")";
    return false;
  }
  return true;
}

Rk4::Rk4(const core::Model& model, const Rk4Options& options)
    : model_(model), options_(options), nx_(model.nx()), nu_(model.nu()), quaternions_(model.quaternion_offsets()) {
  core::require_valid("rk4", options_);
  // Size the first-order buffers now so that the time-critical calls never allocate.
  (void)buffers<double>();
  (void)buffers<core::Dual20>();
  (void)buffers<core::Dual28>();
  (void)buffers<core::Dual40>();
  const bool analytic = model.has_analytic_jacobian();
  if (options_.sensitivities == Sensitivities::variational && !analytic) {
    throw core::ValidationError("rk4.sensitivities",
                                "variational needs a model with an analytic Jacobian (" + model.name() + " has none)");
  }
  use_variational_ = options_.sensitivities == Sensitivities::variational ||
                     (options_.sensitivities == Sensitivities::automatic && analytic);
  const int n = nx_ + nu_;
  var_.x0.resize(nx_);
  var_.xi.resize(nx_);
  var_.xdot.resize(nx_);
  var_.acc.resize(nx_);
  for (RowMatrix* m : {&var_.s0, &var_.si, &var_.k, &var_.sacc}) m->resize(nx_, n);
  var_.fx.resize(nx_, nx_);
  var_.fu.resize(nx_, nu_);
  var_.fx.setZero();
  var_.fu.setZero();
  const std::vector<std::vector<int>> pattern = use_variational_ ? model.analytic_jacobian_pattern() : std::vector<std::vector<int>>{};
  if (static_cast<int>(pattern.size()) == nx_) {
    var_.row_start.push_back(0);
    for (const std::vector<int>& row : pattern) {
      for (int c : row) {
        if (c < 0 || c >= nx_) throw std::logic_error(model.name() + ": analytic_jacobian_pattern column out of range");
        var_.cols.push_back(c);
      }
      var_.row_start.push_back(static_cast<int>(var_.cols.size()));
    }
  }
}

template <class S>
void Rk4::integrate(Buffers<S>& w, std::span<const double> p, double h) {
  const double hs = h / options_.substeps;
  const std::span<const S> u(w.u);
  auto f = [&](const std::vector<S>& x, std::vector<S>& xdot) {
    model_.compute(std::span<const S>(x), u, p, std::span<S>(xdot));
  };
  for (int s = 0; s < options_.substeps; ++s) {
    f(w.x, w.k1);
    for (int i = 0; i < nx_; ++i) w.tmp[i] = w.x[i] + (0.5 * hs) * w.k1[i];
    f(w.tmp, w.k2);
    for (int i = 0; i < nx_; ++i) w.tmp[i] = w.x[i] + (0.5 * hs) * w.k2[i];
    f(w.tmp, w.k3);
    for (int i = 0; i < nx_; ++i) w.tmp[i] = w.x[i] + hs * w.k3[i];
    f(w.tmp, w.k4);
    for (int i = 0; i < nx_; ++i) {
      w.x[i] += (hs / 6.0) * (w.k1[i] + 2.0 * (w.k2[i] + w.k3[i]) + w.k4[i]);
    }
    if (options_.normalize_quaternions) {
      for (int o : quaternions_) {
        const core::Quat<S> q = core::quat_normalized(core::Quat<S>{w.x[o], w.x[o + 1], w.x[o + 2], w.x[o + 3]});
        for (int k = 0; k < 4; ++k) w.x[o + k] = q[k];
      }
    }
  }
}

void Rk4::step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
               std::span<const double> p, double h, Eigen::Ref<Eigen::VectorXd> x_next) {
  Buffers<double>& w = buffers<double>();
  for (int i = 0; i < nx_; ++i) w.x[i] = x[i];
  for (int i = 0; i < nu_; ++i) w.u[i] = u[i];
  integrate(w, p, h);
  for (int i = 0; i < nx_; ++i) x_next[i] = w.x[i];
}

void Rk4::step_with_sensitivities(const Eigen::Ref<const Eigen::VectorXd>& x,
                                  const Eigen::Ref<const Eigen::VectorXd>& u, std::span<const double> p, double h,
                                  Eigen::Ref<Eigen::VectorXd> x_next, Eigen::Ref<Eigen::MatrixXd> a,
                                  Eigen::Ref<Eigen::MatrixXd> b) {
  if (use_variational_) {
    variational_step(x, u, p, h, x_next, a, b);
    return;
  }
  core::for_each_ad_chunk(nx_ + nu_, [&]<class D>(int first, int count) {
    Buffers<D>& w = buffers<D>();
    core::seed_chunk<D>(x, u, first, count, std::span<D>(w.x), std::span<D>(w.u));
    integrate(w, p, h);
    core::harvest_chunk<D>(std::span<const D>(w.x), first, count, x_next, a, b);
  });
}

void Rk4::variational_step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                           std::span<const double> p, double h, Eigen::Ref<Eigen::VectorXd> x_next,
                           Eigen::Ref<Eigen::MatrixXd> a, Eigen::Ref<Eigen::MatrixXd> b) {
  if (options_.fixed_size_kernels && nx_ == 13) {
    if (nu_ == 6) return variational_fixed<13, 6>(x, u, p, h, x_next, a, b);
    if (nu_ == 12) return variational_fixed<13, 12>(x, u, p, h, x_next, a, b);
  }
  Variational& w = var_;
  w.x0 = x;
  w.s0.setZero();
  w.s0.leftCols(nx_).setIdentity();
  variational_pass(w.x0, w.xi, w.xdot, w.acc, w.s0, w.si, w.k, w.sacc, u, p, h);
  x_next = w.x0;
  a = w.s0.leftCols(nx_);
  b = w.s0.rightCols(nu_);
}

template <int NX, int NU>
void Rk4::variational_fixed(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                            std::span<const double> p, double h, Eigen::Ref<Eigen::VectorXd> x_next,
                            Eigen::Ref<Eigen::MatrixXd> a, Eigen::Ref<Eigen::MatrixXd> b) {
  // The same pass with the sizes known to the compiler: the rows of S (NX + NU
  // doubles, padded with zero columns to a multiple of 4 so that a row is whole AVX
  // packets) are combined by unrolled vector code (on the stack: about 8 KB).
  constexpr int kWidth = (NX + NU + 3) / 4 * 4;
  using Vec = Eigen::Matrix<double, NX, 1>;
  using Sens = Eigen::Matrix<double, NX, kWidth, Eigen::RowMajor>;
  Vec x0 = x, xi, xdot, acc;
  Sens s0, si, k, sacc;
  s0.setZero();
  s0.template leftCols<NX>().setIdentity();
  variational_pass(x0, xi, xdot, acc, s0, si, k, sacc, u, p, h);
  x_next = x0;
  a = s0.template leftCols<NX>();
  b = s0.template middleCols<NU>(NX);
}

template <class Vec, class Sens>
void Rk4::variational_pass(Vec& x0, Vec& xi, Vec& xdot, Vec& acc, Sens& s0, Sens& si, Sens& k, Sens& sacc,
                           const Eigen::Ref<const Eigen::VectorXd>& u, std::span<const double> p, double h) {
  // S = d x / d [x0; u] is carried through every stage: for a stage point x_i with
  // sensitivity S_i, K_i = f_x(x_i) S_i + [0 f_u(x_i)] is the sensitivity of k_i.
  Variational& w = var_;  // fx, fu and the sparsity pattern
  const double hs = h / options_.substeps;
  const double c[4] = {0.0, 0.5, 0.5, 1.0};        // stage offsets
  const double weight[4] = {1.0, 2.0, 2.0, 1.0};   // Simpson-like RK4 weights
  for (int sub = 0; sub < options_.substeps; ++sub) {
    acc.setZero();
    sacc.setZero();
    for (int stage = 0; stage < 4; ++stage) {
      if (stage == 0) {
        xi = x0;
        si = s0;
      } else {
        xi = x0 + (c[stage] * hs) * xdot;
        si = s0 + (c[stage] * hs) * k;
      }
      model_.analytic_jacobian(xi, u, p, xdot, w.fx, w.fu);
      if (w.row_start.empty()) {
        k.noalias() = w.fx * si;
      } else {
        // Row r of K: the rows of S that fx(r, .) touches.
        for (int r = 0; r < nx_; ++r) {
          auto kr = k.row(r);
          kr.setZero();
          for (int j = w.row_start[static_cast<std::size_t>(r)]; j < w.row_start[static_cast<std::size_t>(r) + 1]; ++j) {
            const int col = w.cols[static_cast<std::size_t>(j)];
            kr += w.fx(r, col) * si.row(col);
          }
        }
      }
      k.middleCols(nx_, nu_) += w.fu;
      acc += weight[stage] * xdot;
      sacc += weight[stage] * k;
    }
    x0 += (hs / 6.0) * acc;
    s0 += (hs / 6.0) * sacc;
    if (options_.normalize_quaternions) {
      for (int o : quaternions_) {
        // q = q~/|q~|: dq = (I - q q^T) dq~ / |q~|.
        const double r = x0.template segment<4>(o).norm();
        const Eigen::Vector4d q = x0.template segment<4>(o) / r;
        const Eigen::Matrix4d proj = (Eigen::Matrix4d::Identity() - q * q.transpose()) / r;
        x0.template segment<4>(o) = q;
        si.template topRows<4>().noalias() = proj * s0.template middleRows<4>(o);
        s0.template middleRows<4>(o) = si.template topRows<4>();
      }
    }
  }
}

void Rk4::step_second_order(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                            std::span<const double> p, double h, const Eigen::Ref<const Eigen::VectorXd>& lambda,
                            Eigen::Ref<Eigen::VectorXd> x_next, Eigen::Ref<Eigen::MatrixXd> a,
                            Eigen::Ref<Eigen::MatrixXd> b, Eigen::Ref<Eigen::MatrixXd> hess) {
  if (nx_ + nu_ > core::VectorFunction::kMaxHessianInputs) {
    throw std::length_error("Rk4::step_second_order: nx + nu is limited to " +
                            std::to_string(core::VectorFunction::kMaxHessianInputs));
  }
  core::with_second_order_dual(nx_ + nu_, [&]<class D2>() {
    Buffers<D2>& w = buffers<D2>();
    core::seed_second_order<D2>(x, u, std::span<D2>(w.x), std::span<D2>(w.u));
    integrate(w, p, h);
    core::harvest_second_order<D2>(std::span<const D2>(w.x), lambda, x_next, a, b, hess);
  });
}

}  // namespace ocplab::integrators
