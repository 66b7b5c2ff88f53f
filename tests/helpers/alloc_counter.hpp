// Counts global operator new calls, to prove that hot paths allocate nothing. The replaceable
// operator new/delete that feed the counter are defined in exactly one translation unit of a
// test executable (tests/<area>/test_alloc_counter_impl.cpp); include this header anywhere.
#pragma once

#include <cstddef>

namespace gust_test {

/// Number of global operator new / new[] calls since program start (all threads).
std::size_t allocation_count() noexcept;

/// RAII scope: allocations() is the number of allocations since construction.
class AllocationGuard {
 public:
  AllocationGuard() noexcept : start_(allocation_count()) {}
  std::size_t allocations() const noexcept { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace gust_test
