// Configuration validation without exceptions or heap: every config struct has
// `Validation validate() const`, which names the first bad field and its allowed range
// ("disturbance_filter.sigma_force must be > 0 (got -1)"). A run-time object built from an
// invalid configuration does not throw: it reports `configured() == false`, its hot calls
// return Status::kInvalidConfig with safe outputs, and `validation()` says why. The message
// lives in a fixed buffer, so this works on a microcontroller with no heap and no exceptions.
#pragma once

#include <cmath>
#include <cstddef>
#include <string_view>

#include <Eigen/Core>

#include "gust/core/attributes.hpp"

// The formatting of a failure runs once, at setup, and only when something is wrong (GUST_COLD).

namespace gust {

namespace detail {

/// Appends `s` to the NUL-terminated buffer buf[0, cap), truncating; returns the new length.
GUST_COLD inline std::size_t append(char* buf, std::size_t len, std::size_t cap, std::string_view s) noexcept {
  for (char c : s) {
    if (len + 1 >= cap) break;
    buf[len++] = c;
  }
  buf[len] = '\0';
  return len;
}

/// v · 10^k by exact powers of ten (10^0 … 10^22 are exact doubles): one rounding per factor
/// of 10^22, and no libm. Every intermediate lies between v and the result, so nothing
/// overflows when the result is moderate, as in append_number.
GUST_COLD inline double scale_by_power_of_ten(double v, int k) noexcept {
  constexpr double kPow[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                               1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  if (k >= 0) {
    for (; k > 22; k -= 22) v *= 1e22;
    return v * kPow[k];
  }
  for (k = -k; k > 22; k -= 22) v /= 1e22;
  return v / kPow[k];
}

/// Appends a number formatted like printf's "%g" (6 significant digits, trailing zeros
/// stripped, exponent form below 1e-4 and from 1e6). Hand-written so that no libc formatter
/// (which may allocate on newlib) is needed, and without libm's pow and log10, whose tables
/// would cost a microcontroller image about 10 KB of flash for a message that is only ever
/// formatted when a configuration is wrong.
GUST_COLD inline std::size_t append_number(char* buf, std::size_t len, std::size_t cap, double v) noexcept {
  if (std::isnan(v)) return append(buf, len, cap, "nan");
  if (v < 0.0 || (v == 0.0 && std::signbit(v))) {
    len = append(buf, len, cap, "-");
    v = -v;
  }
  if (std::isinf(v)) return append(buf, len, cap, "inf");
  if (v == 0.0) return append(buf, len, cap, "0");
  // Decimal exponent e = floor(log10 v): from the binary exponent (v = m 2^b, m ∈ [0.5, 1), so
  // log10 v ∈ [(b − 1) log10 2, b log10 2)), an estimate at most one too small, corrected on
  // the scaled value. Six significant digits as an integer d in [1e5, 1e6).
  int b = 0;
  (void)std::frexp(v, &b);
  int e = static_cast<int>(std::floor((b - 1) * 0.30102999566398120));
  double scaled = scale_by_power_of_ten(v, 5 - e);
  if (scaled >= 1e6) scaled = scale_by_power_of_ten(v, 5 - ++e);
  long long d = std::llround(scaled);
  if (d >= 1000000) {
    d = (d + 5) / 10;
    ++e;
  } else if (d < 100000) {
    d *= 10;
    --e;
  }
  char digits[7];
  for (int i = 5; i >= 0; --i) {
    digits[i] = static_cast<char>('0' + d % 10);
    d /= 10;
  }
  digits[6] = '\0';
  int last = 5;  // last significant digit after stripping trailing zeros
  while (last > 0 && digits[last] == '0') --last;
  char out[32];
  std::size_t n = 0;
  if (e >= -4 && e < 6) {
    if (e >= 0) {
      for (int i = 0; i <= e; ++i) out[n++] = digits[i];
      if (last > e) {
        out[n++] = '.';
        for (int i = e + 1; i <= last; ++i) out[n++] = digits[i];
      }
    } else {
      out[n++] = '0';
      out[n++] = '.';
      for (int i = 0; i < -e - 1; ++i) out[n++] = '0';
      for (int i = 0; i <= last; ++i) out[n++] = digits[i];
    }
  } else {
    out[n++] = digits[0];
    if (last > 0) {
      out[n++] = '.';
      for (int i = 1; i <= last; ++i) out[n++] = digits[i];
    }
    out[n++] = 'e';
    out[n++] = e < 0 ? '-' : '+';
    const int a = e < 0 ? -e : e;
    if (a >= 100) out[n++] = static_cast<char>('0' + a / 100);
    out[n++] = static_cast<char>('0' + (a / 10) % 10);
    out[n++] = static_cast<char>('0' + a % 10);
  }
  return append(buf, len, cap, std::string_view(out, n));
}

}  // namespace detail

class Validation {
 public:
  /// Room for the qualified field name and the reason; longer messages are truncated.
  static constexpr std::size_t kCapacity = 192;

  explicit Validation(std::string_view prefix = {}) noexcept { set_prefix(prefix, -1); }
  /// Prefix "name[index]", for one element of an array of configs (e.g. "rotor_map[2]").
  Validation(std::string_view prefix, int index) noexcept { set_prefix(prefix, index); }

  bool ok() const noexcept { return !failed_; }
  explicit operator bool() const noexcept { return ok(); }
  /// Empty when valid; otherwise "field must be ... (got ...)" for the first failure.
  std::string_view message() const noexcept { return std::string_view(message_, len_); }
  /// The message as a NUL-terminated string (for printf-style logging).
  const char* c_str() const noexcept { return message_; }

  /// Composes the reason of a failure piece by piece, without a heap:
  ///   if (!cond) v.fail("inertia") << "must satisfy ... (principal moments " << l0 << ")";
  /// Only the first failure of a Validation is kept; a writer on a failed one writes nothing.
  class Writer {
   public:
    Writer& operator<<(std::string_view s) noexcept {
      if (v_ != nullptr) v_->add(s);
      return *this;
    }
    Writer& operator<<(const char* s) noexcept { return *this << std::string_view(s); }
    Writer& operator<<(double x) noexcept {
      if (v_ != nullptr) v_->number(x);
      return *this;
    }
    Writer& operator<<(float x) noexcept { return *this << static_cast<double>(x); }
    Writer& operator<<(int x) noexcept { return *this << static_cast<double>(x); }

   private:
    friend class Validation;
    explicit Writer(Validation* v) noexcept : v_(v) {}
    Validation* v_;
  };
  /// Starts the failure "<prefix>.<field> " (no-op writer if a failure is already recorded).
  Writer fail(std::string_view field) noexcept { return Writer(ok() ? begin_failure(field, -1) : nullptr); }
  /// The same for element `index` of an array field: "<prefix>.<field>[index] ".
  Writer fail(std::string_view field, int index) noexcept {
    return Writer(ok() ? begin_failure(field, index) : nullptr);
  }

  /// Fails with "<field> <what>" when `condition` is false.
  Validation& require(bool condition, std::string_view field, std::string_view what) noexcept {
    if (ok() && !condition) fail_with(field, what);
    return *this;
  }
  Validation& finite(std::string_view field, double v) noexcept {
    if (ok() && !std::isfinite(v)) fail_got(field, -1, "must be finite", v);
    return *this;
  }
  Validation& positive(std::string_view field, double v) noexcept {
    if (ok() && !(std::isfinite(v) && v > 0.0)) fail_got(field, -1, "must be > 0", v);
    return *this;
  }
  Validation& non_negative(std::string_view field, double v) noexcept {
    if (ok() && !(std::isfinite(v) && v >= 0.0)) fail_got(field, -1, "must be >= 0", v);
    return *this;
  }
  Validation& in_range(std::string_view field, double v, double lo, double hi) noexcept {
    if (ok() && !(std::isfinite(v) && v >= lo && v <= hi)) fail_range(field, v, lo, hi);
    return *this;
  }
  Validation& less(std::string_view field_lo, double lo, std::string_view field_hi, double hi) noexcept {
    if (ok() && !(lo < hi)) fail_less(field_lo, lo, field_hi, hi);
    return *this;
  }

  template <typename Derived>
  Validation& all_finite(std::string_view field, const Eigen::MatrixBase<Derived>& m) noexcept {
    for (Eigen::Index i = 0; i < m.size() && ok(); ++i) {
      const double x = static_cast<double>(m.derived().coeff(i));
      if (!std::isfinite(x)) fail_got(field, static_cast<int>(i), "must be finite", x);
    }
    return *this;
  }
  template <typename Derived>
  Validation& all_positive(std::string_view field, const Eigen::MatrixBase<Derived>& m) noexcept {
    for (Eigen::Index i = 0; i < m.size() && ok(); ++i) {
      const double x = static_cast<double>(m.derived().coeff(i));
      if (!(std::isfinite(x) && x > 0.0)) fail_got(field, static_cast<int>(i), "must be > 0", x);
    }
    return *this;
  }
  template <typename Derived>
  Validation& all_non_negative(std::string_view field, const Eigen::MatrixBase<Derived>& m) noexcept {
    for (Eigen::Index i = 0; i < m.size() && ok(); ++i) {
      const double x = static_cast<double>(m.derived().coeff(i));
      if (!(std::isfinite(x) && x >= 0.0)) fail_got(field, static_cast<int>(i), "must be >= 0", x);
    }
    return *this;
  }

  /// Every entry finite and in [lo, hi] (a physically meaningful range, so that a config that
  /// validates can work: a weight of 1e300 overflows the first cost it enters).
  template <typename Derived>
  Validation& all_in_range(std::string_view field, const Eigen::MatrixBase<Derived>& m, double lo,
                           double hi) noexcept {
    for (Eigen::Index i = 0; i < m.size() && ok(); ++i) {
      const double x = static_cast<double>(m.derived().coeff(i));
      if (!(std::isfinite(x) && x >= lo && x <= hi)) fail_range_at(field, static_cast<int>(i), x, lo, hi);
    }
    return *this;
  }

  /// Takes over the first failure of a nested config validated on its own.
  Validation& merge(const Validation& nested) noexcept {
    if (ok() && !nested.ok()) fail_nested(nested);
    return *this;
  }

 private:
  GUST_COLD void set_prefix(std::string_view prefix, int index) noexcept {
    prefix_len_ = detail::append(prefix_, 0, sizeof(prefix_), prefix);
    if (index >= 0) {
      prefix_len_ = detail::append(prefix_, prefix_len_, sizeof(prefix_), "[");
      prefix_len_ = detail::append_number(prefix_, prefix_len_, sizeof(prefix_), index);
      prefix_len_ = detail::append(prefix_, prefix_len_, sizeof(prefix_), "]");
    }
  }
  // "<prefix>.<field>[index] " and the failure recorded; returns this for a Writer.
  GUST_COLD Validation* begin_failure(std::string_view field, int index) noexcept {
    failed_ = true;
    len_ = 0;
    message_[0] = '\0';
    add_qualified(field);
    if (index >= 0) {
      add("[");
      number(index);
      add("]");
    }
    add(" ");
    return this;
  }
  GUST_COLD void fail_with(std::string_view field, std::string_view what) noexcept {
    begin_failure(field, -1);
    add(what);
  }
  GUST_COLD void fail_got(std::string_view field, int index, std::string_view what, double got) noexcept {
    begin_failure(field, index);
    add(what);
    add(" (got ");
    number(got);
    add(")");
  }
  GUST_COLD void fail_range(std::string_view field, double v, double lo, double hi) noexcept {
    fail_range_at(field, -1, v, lo, hi);
  }
  GUST_COLD void fail_range_at(std::string_view field, int index, double v, double lo, double hi) noexcept {
    begin_failure(field, index);
    add("must be in [");
    number(lo);
    add(", ");
    number(hi);
    add("] (got ");
    number(v);
    add(")");
  }
  GUST_COLD void fail_less(std::string_view field_lo, double lo, std::string_view field_hi, double hi) noexcept {
    begin_failure(field_lo, -1);
    add("must be < ");
    add_qualified(field_hi);
    add(" (got ");
    number(lo);
    add(" >= ");
    number(hi);
    add(")");
  }
  GUST_COLD void fail_nested(const Validation& nested) noexcept {
    failed_ = true;
    len_ = 0;
    message_[0] = '\0';
    add(std::string_view(prefix_, prefix_len_));
    if (prefix_len_ > 0) add(".");
    add(nested.message());
  }
  void add_qualified(std::string_view field) noexcept {
    add(std::string_view(prefix_, prefix_len_));
    if (prefix_len_ > 0 && !field.empty()) add(".");
    add(field);
  }
  void add(std::string_view s) noexcept { len_ = detail::append(message_, len_, kCapacity, s); }
  void number(double v) noexcept { len_ = detail::append_number(message_, len_, kCapacity, v); }

  char prefix_[48] = {};
  char message_[kCapacity] = {};
  std::size_t prefix_len_ = 0;
  std::size_t len_ = 0;
  bool failed_ = false;
};

}  // namespace gust
