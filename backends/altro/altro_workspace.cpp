#include "backends/altro/altro_workspace.hpp"

namespace ocplab::backends::altro {

PhaseWorkspace::PhaseWorkspace(const AltroProblem& problem, int width) : nw(width) {
  const int n = problem.horizon(), ndx = problem.ndx(), nz = ndx + nw;
  iterate.x = problem.ocp().initial_state().replicate(1, n + 1);
  iterate.x_trial = iterate.x;
  iterate.w = Eigen::MatrixXd::Zero(nw, n + 1);
  iterate.w_trial = iterate.w;
  stages.resize(static_cast<std::size_t>(n + 1));
  for (int k = 0; k <= n; ++k) {
    StageFactors& s = stages[static_cast<std::size_t>(k)];
    s.e.hzz = Eigen::MatrixXd::Zero(nz, nz);
    s.e.gz = Eigen::VectorXd::Zero(nz);
    s.e.a = Eigen::MatrixXd::Zero(ndx, ndx);
    s.e.b = Eigen::MatrixXd::Zero(ndx, nw);
    s.k = Eigen::MatrixXd::Zero(nw, ndx);
    s.d = Eigen::VectorXd::Zero(nw);
    s.jac_gen = Eigen::MatrixXd::Zero(problem.general_rows(k), nz);
  }
  RiccatiBuffers& r = riccati;
  r.vx = r.qx = Eigen::VectorXd::Zero(ndx);
  r.qu = r.quu_d = Eigen::VectorXd::Zero(nw);
  r.vxx = r.qxx = r.atv = Eigen::MatrixXd::Zero(ndx, ndx);
  r.quu = r.quu_reg = Eigen::MatrixXd::Zero(nw, nw);
  r.qux = r.btv = Eigen::MatrixXd::Zero(nw, ndx);
  // Sized by a factorization, not by LLT(nw): that constructor leaves its info
  // member uninitialized, and moving it out reads an invalid enum (UBSan).
  r.llt.compute(Eigen::MatrixXd::Identity(nw, nw));
  const auto m = static_cast<Eigen::Index>(problem.free_initial().size());
  initial.step = initial.gradient = Eigen::VectorXd::Zero(m);
  initial.hessian = Eigen::MatrixXd::Identity(m, m);
  initial.llt.compute(initial.hessian);
}

AltroWorkspace::AltroWorkspace(const AltroProblem& p)
    : problem(p), dx(Eigen::VectorXd::Zero(p.ndx())), feasible(p, p.nu()) {
  const int n = p.horizon();
  rows.resize(static_cast<std::size_t>(n + 1));
  for (int k = 0; k <= n; ++k) {
    StageRows& s = rows[static_cast<std::size_t>(k)];
    const auto nb = static_cast<Eigen::Index>(p.boxes(k).size());
    const int ng = p.general_rows(k), ns = k < n ? p.ndx() : 0;
    s.c.box = s.lam_box = s.mu_box = Eigen::VectorXd::Zero(nb);
    s.c.gen = s.lam_gen = s.mu_gen = Eigen::VectorXd::Zero(ng);
    s.c_slack = s.lam_slack = Eigen::VectorXd::Zero(ns);
  }
}

PhaseWorkspace& AltroWorkspace::phase(bool slacks) {
  if (!slacks) return feasible;
  if (!infeasible) infeasible.emplace(problem, problem.nu() + problem.ndx());
  return *infeasible;
}

}  // namespace ocplab::backends::altro
