// Heap-allocation counter for "no allocation per step" tests. The counting replacement of every
// global operator new/delete lives in tests/helpers/alloc_counter.cpp, which is compiled once
// (with Catch2's main) into every test executable, so any test can simply write
//     gust_test::AllocationGuard guard;
//     controller.compute(in, &out);
//     REQUIRE(guard.count() == 0);
// Counting is global (any thread): keep Catch2 macros outside the measured region. It sees
// operator new (containers, strings, std::function, new-expressions), not std::malloc, which
// Eigen uses for dynamic-size matrices; gust's hot paths use fixed-size Eigen types only.
// A guard in an executable without the counting operators reports kNotCounting, so it can never
// pass vacuously.
#pragma once

#include <atomic>
#include <cstddef>

namespace gust_test {

namespace detail {
inline std::atomic<std::size_t>& allocation_counter() noexcept {
  static std::atomic<std::size_t> count{0};
  return count;
}
inline std::atomic<bool>& counting_installed_flag() noexcept {
  static std::atomic<bool> installed{false};
  return installed;
}
}  // namespace detail

/// Number of global operator new calls since program start.
inline std::size_t allocation_count() noexcept {
  return detail::allocation_counter().load(std::memory_order_relaxed);
}

/// True once the counting operator new has run in this process.
inline bool counting_operators_installed() noexcept {
  return detail::counting_installed_flag().load(std::memory_order_relaxed);
}

/// RAII: counts the allocations made during its lifetime. When the counting operators are not
/// linked into the executable, count() is kNotCounting, so `REQUIRE(guard.count() == 0)` fails
/// rather than passing vacuously (tests/core/test_alloc_counter.cpp tests the counter itself).
class AllocationGuard {
 public:
  static constexpr std::size_t kNotCounting = ~std::size_t{0};
  AllocationGuard() noexcept : start_(allocation_count()) {}
  std::size_t count() const noexcept {
    return counting_operators_installed() ? allocation_count() - start_ : kNotCounting;
  }

 private:
  std::size_t start_;
};

}  // namespace gust_test
