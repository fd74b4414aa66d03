#pragma once
// One status taxonomy for every backend, integrator and controller (DESIGN.md).
#include <string>
#include <string_view>

namespace ocplab::core {

enum class StatusCode {
  success,
  acceptable,
  max_iterations,
  timeout,
  no_progress,
  qp_infeasible,
  locally_infeasible,
  qp_numerical_failure,
  nan_detected,
  diverged,
  integrator_failure,
  invalid_input,
  internal_error,
};

/// Where a NaN was first seen (meaningful only with StatusCode::nan_detected).
enum class NanOrigin { none, input, model, derivative, qp };

struct Status {
  StatusCode code = StatusCode::success;
  NanOrigin nan_origin = NanOrigin::none;
  int native_code = 0;  // the wrapped library's own return code (e.g. CVODE's flag)
  std::string message;

  [[nodiscard]] bool ok() const {
    return code == StatusCode::success || code == StatusCode::acceptable;
  }
  static Status Success() { return {}; }
};

std::string_view to_string(StatusCode code);
std::string_view to_string(NanOrigin origin);
/// "integrator_failure (native -4): CV_CONV_FAILURE ..." — for logs and CLI output.
std::string describe(const Status& status);

}  // namespace ocplab::core
