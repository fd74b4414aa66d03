#include "core/validation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <sstream>

namespace ocplab::core {

std::string format_number(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

void require_finite(const std::string& field, double value) {
  if (!std::isfinite(value)) throw ValidationError(field, "must be finite (got " + format_number(value) + ")");
}

void require_finite(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& value) {
  for (Eigen::Index j = 0; j < value.cols(); ++j) {
    for (Eigen::Index i = 0; i < value.rows(); ++i) {
      if (!std::isfinite(value(i, j))) {
        const std::string where = value.cols() == 1
                                      ? "[" + std::to_string(i) + "]"
                                      : "[" + std::to_string(i) + "][" + std::to_string(j) + "]";
        throw ValidationError(field + where, "must be finite (got " + format_number(value(i, j)) + ")");
      }
    }
  }
}

void require_positive(const std::string& field, double value) {
  require_finite(field, value);
  if (!(value > 0.0)) throw ValidationError(field, "must be positive (got " + format_number(value) + ")");
}

void require_nonnegative(const std::string& field, double value) {
  require_finite(field, value);
  if (value < 0.0) throw ValidationError(field, "must be non-negative (got " + format_number(value) + ")");
}

void require_spd(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  require_finite(field, m);
  if (m.rows() != m.cols()) throw ValidationError(field, "must be square");
  const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
    throw ValidationError(field, "must be symmetric");
  }
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success) throw ValidationError(field, "not positive definite");
}

void require_unit_quaternion(const std::string& field, const Eigen::Ref<const Eigen::VectorXd>& q,
                             double tol) {
  if (q.size() != 4) throw ValidationError(field, "must have 4 components [w, x, y, z]");
  require_finite(field, q);
  const double n = q.norm();
  if (std::abs(n - 1.0) > tol) {
    throw ValidationError(field, "not a unit quaternion (norm " + format_number(n) + ")");
  }
}

void require_rotation(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& r, double tol) {
  if (r.rows() != 3 || r.cols() != 3) throw ValidationError(field, "must be 3x3");
  require_finite(field, r);
  const double orth = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth > tol || r.determinant() < 0.0) throw ValidationError(field, "not a rotation matrix");
}

}  // namespace ocplab::core
