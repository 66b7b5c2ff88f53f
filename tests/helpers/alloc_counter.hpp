// Heap-allocation counter for "no allocation per step" tests. Every test executable that uses
// it must replace the global operator new/delete in exactly ONE translation unit, by defining
// GUST_TEST_ALLOC_COUNTER_DEFINE_OPERATORS before including this header there; all other TUs
// just include it and use AllocationGuard:
//     gust_test::AllocationGuard guard;
//     controller.compute(in, &out);
//     REQUIRE(guard.count() == 0);
// Counting is global (any thread), so keep Catch2 macros outside the measured region.
// counting_operators_installed() lets a test prove the replacement is linked in, so a guard
// can never pass vacuously.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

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

/// Number of global operator new calls since program start (0 forever if not installed).
inline std::size_t allocation_count() noexcept {
  return detail::allocation_counter().load(std::memory_order_relaxed);
}

/// True once a replaced operator new has run in this process.
inline bool counting_operators_installed() noexcept {
  return detail::counting_installed_flag().load(std::memory_order_relaxed);
}

/// RAII: counts the allocations made during its lifetime.
class AllocationGuard {
 public:
  AllocationGuard() noexcept : start_(allocation_count()) {}
  std::size_t count() const noexcept { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace gust_test

#ifdef GUST_TEST_ALLOC_COUNTER_DEFINE_OPERATORS
namespace gust_test {
namespace detail {
inline void* counted_malloc(std::size_t n, std::size_t align) noexcept {
  allocation_counter().fetch_add(1, std::memory_order_relaxed);
  counting_installed_flag().store(true, std::memory_order_relaxed);
  if (n == 0) n = 1;
  if (align <= alignof(std::max_align_t)) return std::malloc(n);
  return std::aligned_alloc(align, (n + align - 1) / align * align);
}
inline void* counted_new(std::size_t n, std::size_t align) {
  void* p = counted_malloc(n, align);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace detail
}  // namespace gust_test

void* operator new(std::size_t n) { return gust_test::detail::counted_new(n, 0); }
void* operator new[](std::size_t n) { return gust_test::detail::counted_new(n, 0); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return gust_test::detail::counted_malloc(n, 0);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return gust_test::detail::counted_malloc(n, 0);
}
void* operator new(std::size_t n, std::align_val_t a) {
  return gust_test::detail::counted_new(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return gust_test::detail::counted_new(n, static_cast<std::size_t>(a));
}
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return gust_test::detail::counted_malloc(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return gust_test::detail::counted_malloc(n, static_cast<std::size_t>(a));
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
#endif  // GUST_TEST_ALLOC_COUNTER_DEFINE_OPERATORS
