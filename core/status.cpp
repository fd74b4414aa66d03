#include "core/status.hpp"

namespace ocplab::core {

std::string_view to_string(StatusCode code) {
  switch (code) {
    case StatusCode::success: return "success";
    case StatusCode::acceptable: return "acceptable";
    case StatusCode::max_iterations: return "max_iterations";
    case StatusCode::timeout: return "timeout";
    case StatusCode::no_progress: return "no_progress";
    case StatusCode::qp_infeasible: return "qp_infeasible";
    case StatusCode::locally_infeasible: return "locally_infeasible";
    case StatusCode::qp_numerical_failure: return "qp_numerical_failure";
    case StatusCode::nan_detected: return "nan_detected";
    case StatusCode::diverged: return "diverged";
    case StatusCode::integrator_failure: return "integrator_failure";
    case StatusCode::invalid_input: return "invalid_input";
    case StatusCode::internal_error: return "internal_error";
  }
  return "internal_error";
}

std::string_view to_string(NanOrigin origin) {
  switch (origin) {
    case NanOrigin::none: return "none";
    case NanOrigin::input: return "input";
    case NanOrigin::model: return "model";
    case NanOrigin::derivative: return "derivative";
    case NanOrigin::qp: return "qp";
  }
  return "none";
}

std::string describe(const Status& status) {
  std::string s(to_string(status.code));
  if (status.code == StatusCode::nan_detected) {
    s += " (origin: ";
    s += to_string(status.nan_origin);
    s += ")";
  }
  if (status.native_code != 0) s += " (native " + std::to_string(status.native_code) + ")";
  if (!status.message.empty()) s += ": " + status.message;
  return s;
}

}  // namespace ocplab::core
