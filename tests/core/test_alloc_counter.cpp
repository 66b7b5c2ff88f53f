// The allocation counter every no-allocation test relies on (tests/helpers/alloc_counter.*)
// really counts every form of operator new, so such a test cannot pass vacuously.
#include "helpers/alloc_counter.hpp"

#include <catch2/catch.hpp>

#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <vector>

TEST_CASE("allocation counter counts every form of operator new", "[alloc]") {
  REQUIRE(gust_test::counting_operators_installed());
  const gust_test::AllocationGuard counter;
  void* p = ::operator new(64);
  ::operator delete(p);
  void* q = ::operator new[](32, std::nothrow);
  ::operator delete[](q, std::nothrow);
  void* r = ::operator new(256, std::align_val_t{64});
  REQUIRE(reinterpret_cast<std::uintptr_t>(r) % 64 == 0);
  ::operator delete(r, std::align_val_t{64});
  REQUIRE(counter.count() == 3);
  std::vector<double> v(100, 1.0);
  std::string s(200, 'x');
  REQUIRE(counter.count() >= 5);
  REQUIRE(v.size() + s.size() == 300);
}
