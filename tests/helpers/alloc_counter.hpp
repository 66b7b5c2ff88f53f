// Counts global heap allocations, to prove hot paths allocate nothing. The counter and the RAII
// guard are header-only; the replaceable global operator new/delete that feed the counter must
// be defined in exactly ONE translation unit of a test executable, by writing
//   #define GUST_TEST_DEFINE_ALLOC_OPERATORS
//   #include "helpers/alloc_counter.hpp"
// there. Without those operators the guard counts nothing (and says so: operators_installed()).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace gust_test {

inline std::atomic<std::uint64_t>& allocation_count() noexcept {
  static std::atomic<std::uint64_t> count{0};
  return count;
}
inline std::atomic<bool>& alloc_operators_installed_flag() noexcept {
  static std::atomic<bool> installed{false};
  return installed;
}
/// True when this executable routes operator new through the counter.
inline bool operators_installed() noexcept { return alloc_operators_installed_flag().load(); }

/// Allocations made while the guard is alive: `AllocGuard g; hot_path(); REQUIRE(g.count() == 0);`
class AllocGuard {
 public:
  AllocGuard() noexcept : start_(allocation_count().load()) {}
  std::uint64_t count() const noexcept { return allocation_count().load() - start_; }

 private:
  std::uint64_t start_;
};

}  // namespace gust_test

#ifdef GUST_TEST_DEFINE_ALLOC_OPERATORS
namespace gust_test::detail {
inline void* counted_alloc(std::size_t n) {
  allocation_count().fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
inline void* counted_alloc_aligned(std::size_t n, std::size_t align) {
  allocation_count().fetch_add(1, std::memory_order_relaxed);
  const std::size_t rounded = (n + align - 1) / align * align;
  if (void* p = std::aligned_alloc(align, rounded == 0 ? align : rounded)) return p;
  throw std::bad_alloc();
}
const bool g_alloc_operators_installed = (alloc_operators_installed_flag().store(true), true);
}  // namespace gust_test::detail

void* operator new(std::size_t n) { return gust_test::detail::counted_alloc(n); }
void* operator new[](std::size_t n) { return gust_test::detail::counted_alloc(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return gust_test::detail::counted_alloc(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return gust_test::detail::counted_alloc(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t a) {
  return gust_test::detail::counted_alloc_aligned(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return gust_test::detail::counted_alloc_aligned(n, static_cast<std::size_t>(a));
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#endif
