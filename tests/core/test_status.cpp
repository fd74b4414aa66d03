#include "core/status.hpp"

#include <gtest/gtest.h>

#include <set>

namespace ocplab::core {
namespace {

TEST(Status, NamesAreDistinctAndOnlySuccessAndAcceptableAreOk) {
  const StatusCode all[] = {StatusCode::success,         StatusCode::acceptable,         StatusCode::max_iterations,
                            StatusCode::timeout,         StatusCode::no_progress,        StatusCode::qp_infeasible,
                            StatusCode::locally_infeasible, StatusCode::qp_numerical_failure, StatusCode::nan_detected,
                            StatusCode::diverged,        StatusCode::integrator_failure, StatusCode::invalid_input,
                            StatusCode::internal_error};
  std::set<std::string> names;
  for (StatusCode c : all) {
    names.insert(std::string(to_string(c)));
    Status s;
    s.code = c;
    EXPECT_EQ(s.ok(), c == StatusCode::success || c == StatusCode::acceptable) << to_string(c);
  }
  EXPECT_EQ(names.size(), std::size(all));
}

TEST(Status, DescribeCarriesOriginNativeCodeAndMessage) {
  Status s{StatusCode::nan_detected, NanOrigin::model, -8, "rhs returned NaN"};
  EXPECT_EQ(describe(s), "nan_detected (origin: model) (native -8): rhs returned NaN");
}

}  // namespace
}  // namespace ocplab::core
