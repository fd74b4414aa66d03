#pragma once
// Counts C++ heap allocations (global operator new) inside a scope, to prove
// that time-critical code does not allocate.  Link the test executable with the
// ocplab_test_allocations object library, which replaces operator new.
namespace ocplab::testing {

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
