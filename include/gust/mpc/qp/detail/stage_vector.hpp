// The per-stage storage of the QP solvers (active_set.hpp, interior_point.hpp): stages 0..N,
// allocated once at construction, indexed with a checked stage number (GUST_ASSERT).
#pragma once

#include <cstddef>
#include <vector>

#include "gust/core/assert.hpp"

namespace gust::mpc::detail {

template <class Stage>
class StageVector {
 public:
  explicit StageVector(int N) : v_(static_cast<std::size_t>(N + 1)) {}

  Stage& operator[](int k) noexcept {
    GUST_ASSERT(k >= 0 && static_cast<std::size_t>(k) < v_.size(), "QP stage index outside 0..N");
    return v_[static_cast<std::size_t>(k)];
  }
  const Stage& operator[](int k) const noexcept {
    GUST_ASSERT(k >= 0 && static_cast<std::size_t>(k) < v_.size(), "QP stage index outside 0..N");
    return v_[static_cast<std::size_t>(k)];
  }
  auto begin() noexcept { return v_.begin(); }
  auto end() noexcept { return v_.end(); }
  auto begin() const noexcept { return v_.begin(); }
  auto end() const noexcept { return v_.end(); }
  /// Heap memory held.
  std::size_t heap_bytes() const noexcept { return v_.size() * sizeof(Stage); }

 private:
  std::vector<Stage> v_;
};

}  // namespace gust::mpc::detail
