// Checks for run-time objects built from an invalid configuration: they do not throw, report
// configured() == false, and their validation() names the bad field.
#pragma once

#include <catch2/catch.hpp>

#include <string>
#include <string_view>

namespace gust_test {

template <class T>
void check_unconfigured(const T& object, std::string_view field) {
  CHECK_FALSE(object.configured());
  const std::string message(object.validation().message());
  INFO("validation: " << message);
  CHECK(message.find(field) != std::string::npos);
}

}  // namespace gust_test
