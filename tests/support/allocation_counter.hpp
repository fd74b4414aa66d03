#pragma once
// Counts C++ heap allocations (global operator new) inside a scope, to prove
// that time-critical code does not allocate.  Link the test executable with the
// ocplab_test_allocations object library, which replaces operator new.
namespace ocplab::testing {

/// False in sanitizer builds (OCPLAB_SANITIZE): AddressSanitizer owns malloc and
/// operator new and allocates for its own bookkeeping, so counts mean nothing there.
/// Tests of "does not allocate" skip (or skip that assertion) when it is false.
[[nodiscard]] bool allocation_counting_available();

class AllocationScope {
 public:
  AllocationScope();   // starts counting (scopes do not nest)
  ~AllocationScope();  // stops counting
  AllocationScope(const AllocationScope&) = delete;
  AllocationScope& operator=(const AllocationScope&) = delete;
  /// Allocations since the scope began.
  [[nodiscard]] long count() const;
};

}  // namespace ocplab::testing

/// At the top of a test that only checks allocations: skips it in sanitizer builds.
#define OCPLAB_SKIP_WITHOUT_ALLOCATION_COUNTING()                                                \
  do {                                                                                          \
    if (!::ocplab::testing::allocation_counting_available())                                     \
      GTEST_SKIP() << "allocation counting is unavailable in sanitizer builds (OCPLAB_SANITIZE)"; \
  } while (false)
