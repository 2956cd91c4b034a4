#pragma once
// Counts the calls of the global operator new (replaced in allocation_counter.cpp for this test executable),
// so a test can assert that a loop allocates nothing.
#include <cstddef>

namespace slamlens::testing {

std::size_t allocations();  // operator new calls so far, on any thread

// The allocations made while it lives.
class AllocationScope {
 public:
  AllocationScope() : start_(allocations()) {}
  std::size_t count() const { return allocations() - start_; }

 private:
  std::size_t start_;
};

}  // namespace slamlens::testing
