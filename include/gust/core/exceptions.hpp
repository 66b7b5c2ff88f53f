// Needs C++ exceptions. The guard of gust's offline headers (thrust-stand CSV import, rotor-map
// calibration and files, the simulator, the tools) and their throwing form of validation.
// Run-time code never includes this: it reports bad configuration through Validation/Status.
#pragma once

#if !defined(__cpp_exceptions) && !defined(__EXCEPTIONS)
#error "this gust header is offline code (CSV import, calibration, simulator, tools) and needs C++ exceptions; the run-time API (gust/gust.hpp) builds with -fno-exceptions, gust/offline.hpp does not"
#endif

#include <stdexcept>
#include <string>

#include "gust/core/validate.hpp"

namespace gust {

/// Throws std::invalid_argument with the message when `v` is invalid.
inline void throw_if_invalid(const Validation& v) {
  if (!v.ok()) throw std::invalid_argument(std::string(v.message()));
}

/// Validates a config with a `validate()` member and throws std::invalid_argument naming the
/// bad field. For offline constructors: `explicit Foo(Config c) : cfg_(validated(c))`.
template <typename Config>
const Config& validated(const Config& config) {
  throw_if_invalid(config.validate());
  return config;
}

}  // namespace gust
