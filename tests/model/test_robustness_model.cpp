// Regression tests of issue 15 item 18 in gust/model: vehicle parameters that validated but
// could never work (a mass of 1e300 kg, an inertia of 1e300 kg·m², a rotor 1e300 m away) are
// rejected, naming the field and its range. (Item 14, the thrust-stand parser's finiteness
// after unit scaling, is tested in test_thrust_stand_csv.cpp.)
#include <catch2/catch.hpp>

#include <string>

#include "gust/model/rigid_body.hpp"
#include "gust/model/vehicle.hpp"

namespace {
bool has(const gust::Validation& v, const char* text) {
  INFO(v.message());
  return !v.ok() && std::string(v.message()).find(text) != std::string::npos;
}
}  // namespace

TEST_CASE("robustness: vehicle parameters are bounded to their physical range", "[model][config][robust]") {
  auto v = gust::hummingbird_700g<double>();
  REQUIRE(v.validate().ok());
  v.mass = 1e300;
  CHECK(has(v.validate(), "vehicle.mass must be in ["));
  v = gust::hummingbird_700g<double>();
  v.inertia(0, 0) = 1e300;
  CHECK(has(v.validate(), "vehicle.inertia[0] must be in ["));
  v = gust::hummingbird_700g<double>();
  v.rotor_position_B(1, 0) = 1e300;  // column-major: entry 1
  CHECK(has(v.validate(), "vehicle.rotor_position_B[1] must be in ["));
  gust::RigidBody<double>::Params p;
  p.mass = 1e300;
  CHECK(has(p.validate(), "mass must be in ["));
  // The messages of the lower bounds are unchanged.
  v = gust::hummingbird_700g<double>();
  v.mass = 0.0;
  CHECK(has(v.validate(), "vehicle.mass must be > 0"));
}
