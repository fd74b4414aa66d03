#include "tests/support/nlp_check.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

namespace ocplab::testing {
namespace {

constexpr std::size_t kMaxListedErrors = 20;

void validate_pattern(const core::SparsityPattern& p, const std::string& what, int rows, int cols,
                      bool lower_triangular, std::vector<std::string>& errors) {
  auto add = [&](const std::string& e) {
    if (errors.size() < kMaxListedErrors) errors.push_back(e);
  };
  if (p.rows.size() != p.cols.size()) {
    add(what + ": " + std::to_string(p.rows.size()) + " row indices but " + std::to_string(p.cols.size()) +
        " column indices");
    return;
  }
  std::set<std::pair<int, int>> seen;
  for (std::size_t i = 0; i < p.rows.size(); ++i) {
    const int r = p.rows[i], c = p.cols[i];
    const std::string at = what + " entry " + std::to_string(i) + " (" + std::to_string(r) + ", " +
                           std::to_string(c) + ")";
    if (r < 0 || r >= rows || c < 0 || c >= cols) {
      add(at + ": out of range " + std::to_string(rows) + " x " + std::to_string(cols));
      continue;
    }
    if (lower_triangular && r < c) add(at + ": above the diagonal");
    if (!seen.insert({r, c}).second) add(at + ": duplicate");
  }
}

std::span<const double> view(const Eigen::VectorXd& v) { return {v.data(), static_cast<std::size_t>(v.size())}; }
std::span<double> view(Eigen::VectorXd& v) { return {v.data(), static_cast<std::size_t>(v.size())}; }

/// Scatters triplet values into a dense matrix (duplicates summed, as solvers do);
/// entries out of range are skipped (they are structure errors).
Eigen::MatrixXd scatter(const core::SparsityPattern& p, std::span<const double> values, int rows, int cols) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(rows, cols);
  const std::size_t n = std::min(p.rows.size(), p.cols.size());
  for (std::size_t i = 0; i < n; ++i) {
    const int r = p.rows[i], c = p.cols[i];
    if (r >= 0 && r < rows && c >= 0 && c < cols) m(r, c) += values[i];
  }
  return m;
}

void record(EntryMismatch& m, int row, int col, double analytic, double numeric, double scale) {
  const double denom = std::max(std::abs(numeric), scale);
  double e = std::abs(analytic - numeric) / denom;
  if (std::isnan(e)) e = std::numeric_limits<double>::infinity();
  if (m.row < 0 || e > m.error) {
    m.error = e;
    m.row = row;
    m.col = col;
    m.analytic = analytic;
    m.numeric = numeric;
  }
}

}  // namespace

std::string EntryMismatch::describe(const std::string& what) const {
  std::ostringstream os;
  os.precision(6);
  os << what << ": max scaled error " << error;
  if (row >= 0) {
    os << " at (" << row;
    if (col >= 0) os << ", " << col;
    os << "): analytic " << analytic << ", finite differences " << numeric;
  }
  return os.str();
}

double NlpCheckResult::max_error() const {
  return std::max({gradient.error, jacobian.error, hessian_checked ? hessian.error : 0.0});
}

bool NlpCheckResult::ok() const {
  return evaluated && structure_errors.empty() && max_error() <= tolerance;
}

std::string NlpCheckResult::report() const {
  std::ostringstream os;
  for (const std::string& f : failures) os << "evaluation failed: " << f << "\n";
  for (const std::string& e : structure_errors) os << "structure: " << e << "\n";
  os << gradient.describe("gradient") << "\n" << jacobian.describe("jacobian") << "\n";
  if (hessian_checked) {
    os << hessian.describe("hessian") << "\n";
  } else {
    os << "hessian: not checked\n";
  }
  return os.str();
}

std::vector<std::string> check_nlp_structures(const core::Nlp& nlp) {
  std::vector<std::string> errors;
  const int nz = nlp.num_variables(), ng = nlp.num_constraints();
  validate_pattern(nlp.jacobian_structure(), "jacobian_structure", ng, nz, false, errors);
  if (nlp.has_hessian()) validate_pattern(nlp.hessian_structure(), "hessian_structure", nz, nz, true, errors);
  return errors;
}

NlpCheckResult check_nlp(core::Nlp& nlp, std::span<const double> z_in, std::span<const double> lambda_in,
                         double sigma, const NlpCheckOptions& options) {
  NlpCheckResult result;
  result.tolerance = options.tolerance;
  result.structure_errors = check_nlp_structures(nlp);
  const int nz = nlp.num_variables(), ng = nlp.num_constraints();
  if (static_cast<int>(z_in.size()) != nz || static_cast<int>(lambda_in.size()) != ng) {
    result.evaluated = false;
    result.failures.push_back("z or lambda has the wrong size");
    return result;
  }
  const core::SparsityPattern& jac = nlp.jacobian_structure();
  const Eigen::Map<const Eigen::VectorXd> lambda(lambda_in.data(), ng);
  auto fail = [&](const std::string& what) {
    result.evaluated = false;
    if (result.failures.size() < kMaxListedErrors) result.failures.push_back(what);
  };

  Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(z_in.data(), nz);
  auto objective = [&](const Eigen::VectorXd& at) {
    double f = 0.0;
    if (!nlp.objective(view(at), f)) fail("objective");
    return f;
  };
  auto constraints = [&](const Eigen::VectorXd& at) {
    Eigen::VectorXd g(ng);
    if (!nlp.constraints(view(at), view(g))) fail("constraints");
    return g;
  };
  auto gradient = [&](const Eigen::VectorXd& at) {
    Eigen::VectorXd g(nz);
    if (!nlp.gradient(view(at), view(g))) fail("gradient");
    return g;
  };
  auto jacobian = [&](const Eigen::VectorXd& at) {
    std::vector<double> v(static_cast<std::size_t>(jac.nnz()));
    if (!nlp.jacobian(view(at), v)) fail("jacobian");
    return scatter(jac, v, ng, nz);
  };
  // sigma * grad f + J^T lambda.
  auto lagrangian_gradient = [&](const Eigen::VectorXd& at) -> Eigen::VectorXd {
    return sigma * gradient(at) + jacobian(at).transpose() * lambda;
  };

  const Eigen::VectorXd grad = gradient(z);
  const Eigen::MatrixXd jac_dense = jacobian(z);
  const bool with_hessian = options.check_hessian && nlp.has_hessian();
  Eigen::MatrixXd hess_fd = Eigen::MatrixXd::Zero(with_hessian ? nz : 0, with_hessian ? nz : 0);
  Eigen::MatrixXd jac_fd(ng, nz);
  Eigen::VectorXd grad_fd(nz);
  for (int j = 0; j < nz; ++j) {
    const double h = options.step * std::max(1.0, std::abs(z[j]));
    Eigen::VectorXd zp = z, zm = z;
    zp[j] += h;
    zm[j] -= h;
    const double dz = zp[j] - zm[j];  // the step actually taken
    grad_fd[j] = (objective(zp) - objective(zm)) / dz;
    jac_fd.col(j) = (constraints(zp) - constraints(zm)) / dz;
    if (with_hessian) hess_fd.col(j) = (lagrangian_gradient(zp) - lagrangian_gradient(zm)) / dz;
  }

  for (int j = 0; j < nz; ++j) record(result.gradient, j, -1, grad[j], grad_fd[j], options.scale);
  for (int r = 0; r < ng; ++r) {
    for (int c = 0; c < nz; ++c) record(result.jacobian, r, c, jac_dense(r, c), jac_fd(r, c), options.scale);
  }

  if (with_hessian) {
    result.hessian_checked = true;
    const core::SparsityPattern& hs = nlp.hessian_structure();
    std::vector<double> v(static_cast<std::size_t>(hs.nnz()));
    if (!nlp.hessian(view(z), sigma, lambda_in, v)) fail("hessian");
    // Entries above the diagonal are structure errors; mirror them so that their
    // values are still compared (a solver reading the lower triangle would miss them).
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(nz, nz);
    const std::size_t n = std::min(hs.rows.size(), hs.cols.size());
    for (std::size_t i = 0; i < n; ++i) {
      int r = hs.rows[i], c = hs.cols[i];
      if (r < 0 || r >= nz || c < 0 || c >= nz) continue;
      if (r < c) std::swap(r, c);
      h(r, c) += v[i];
    }
    const Eigen::MatrixXd sym = 0.5 * (hess_fd + hess_fd.transpose());
    for (int r = 0; r < nz; ++r) {
      for (int c = 0; c <= r; ++c) record(result.hessian, r, c, h(r, c), sym(r, c), options.scale);
    }
  }
  return result;
}

}  // namespace ocplab::testing
