#pragma once
// Load-time and construction-time checks.  Every failure throws ValidationError
// whose message starts with the path of the offending field, e.g.
// "bodies[1].mass: must be positive (got -2)".
#include <Eigen/Core>
#include <stdexcept>
#include <string>

namespace ocplab::core {

class ValidationError : public std::invalid_argument {
 public:
  ValidationError(std::string field, const std::string& what)
      : std::invalid_argument(field + ": " + what), field_(std::move(field)) {}
  [[nodiscard]] const std::string& field() const { return field_; }

 private:
  std::string field_;
};

void require_finite(const std::string& field, double value);
void require_finite(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& value);
void require_positive(const std::string& field, double value);
void require_nonnegative(const std::string& field, double value);
/// Symmetric (to 1e-9 relative) and positive definite (Cholesky succeeds).
void require_spd(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& m);
/// A 4-vector [w, x, y, z] whose norm is within tol of 1.
void require_unit_quaternion(const std::string& field, const Eigen::Ref<const Eigen::VectorXd>& q,
                             double tol = 1e-9);
/// The orthonormal right-handed rotation check (R^T R = I, det R = +1, to tol).
void require_rotation(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& r,
                      double tol = 1e-9);

/// Formats a double for messages ("-2", "nan", "1.5e-09").
std::string format_number(double v);

}  // namespace ocplab::core

namespace ocplab::core {

/// Calls options.is_valid(&error) (Ceres-style, error = "field: reason") and
/// throws ValidationError("<prefix>.field", reason) when it fails.
template <class Options>
void require_valid(const std::string& prefix, const Options& options) {
  std::string error;
  if (options.is_valid(&error)) return;
  const auto colon = error.find(": ");
  if (colon == std::string::npos) throw ValidationError(prefix, error);
  throw ValidationError(prefix + "." + error.substr(0, colon), error.substr(colon + 2));
}

}  // namespace ocplab::core
