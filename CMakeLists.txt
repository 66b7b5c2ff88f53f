# gust: header-only C++17 library for multirotor disturbance estimation and rejection.
cmake_minimum_required(VERSION 3.16)

project(gust
  VERSION 0.1.0
  DESCRIPTION "Multirotor disturbance estimation and rejection (EKF/UKF, PID, in-house SQP MPC)"
  LANGUAGES CXX)

# Top-level detection: tests, examples and benchmarks default to OFF when gust is
# consumed through add_subdirectory() or FetchContent.
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(GUST_IS_TOP_LEVEL ON)
else()
  set(GUST_IS_TOP_LEVEL OFF)
endif()

option(GUST_BUILD_TESTS "Build the Catch2 test suite" ${GUST_IS_TOP_LEVEL})
option(GUST_BUILD_EXAMPLES "Build the example programs" ${GUST_IS_TOP_LEVEL})
option(GUST_BUILD_BENCHMARKS "Build the benchmark programs" ${GUST_IS_TOP_LEVEL})
option(GUST_SANITIZE "Build gust's own targets with AddressSanitizer + UBSan" OFF)
option(GUST_INSTALL "Generate the install target" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

if(GUST_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ccache only on request: a clean CI clone never hits, and a developer opts in.
option(GUST_USE_CCACHE "Compile gust's own targets through ccache" OFF)
if(GUST_IS_TOP_LEVEL AND GUST_USE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(GUST_CCACHE ccache REQUIRED)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${GUST_CCACHE}")
endif()

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
endif()

# Ipopt is only a reference backend for tests and benchmarks; never a dependency of gust.
find_package(PkgConfig QUIET)
set(GUST_IPOPT_FOUND OFF)
if(PkgConfig_FOUND)
  pkg_check_modules(IPOPT QUIET IMPORTED_TARGET ipopt)
  if(IPOPT_FOUND)
    set(GUST_IPOPT_FOUND ON)
  endif()
endif()
option(GUST_WITH_IPOPT "Build the Ipopt reference backend (tests/benchmarks only)" ${GUST_IPOPT_FOUND})
if(GUST_WITH_IPOPT AND NOT GUST_IPOPT_FOUND)
  message(FATAL_ERROR "GUST_WITH_IPOPT=ON but Ipopt was not found through pkg-config "
                      "(Debian/Ubuntu: apt-get install coinor-libipopt-dev)")
endif()

# ---------------------------------------------------------------------------
# The library: a header-only INTERFACE target whose only public dependency is Eigen.
include(GNUInstallDirs)
add_library(gust INTERFACE)
add_library(gust::gust ALIAS gust)
target_include_directories(gust INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(gust INTERFACE Eigen3::Eigen)
target_compile_features(gust INTERFACE cxx_std_17)

# Warnings and sanitizers for gust's own targets only; consumers never inherit them.
add_library(gust_project_options INTERFACE)
target_compile_options(gust_project_options INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-Wall -Wextra -Wpedantic -Werror -Wshadow=local -Wnon-virtual-dtor>)
if(GUST_SANITIZE)
  # GCC's -Wmaybe-uninitialized is unreliable under the sanitizers' instrumentation (it fires
  # inside libstdc++'s std::function at -O1), so it is not promoted to an error there.
  # UBSan runs every check but the two pointer checks, alignment and null: together they double
  # the compile time of an Eigen-heavy test file (measured on test_disturbance_filters.cpp:
  # 61 s with them, 31 s without, ASan alone 25 s), because they instrument every reference to
  # an Eigen object. What they would find is still found: a null dereference faults and ASan
  # reports it with its stack, and a misaligned Eigen object trips Eigen's own alignment
  # assertion (assertions are on in this build). GUST_SANITIZE_ALL=ON restores them.
  option(GUST_SANITIZE_ALL "UBSan's alignment and null checks too (doubles the compile time)" OFF)
  set(gust_ubsan_skip $<$<NOT:$<BOOL:${GUST_SANITIZE_ALL}>>:-fno-sanitize=alignment,null>)
  target_compile_options(gust_project_options INTERFACE
    -fsanitize=address,undefined ${gust_ubsan_skip} -fno-omit-frame-pointer -fno-sanitize-recover=undefined
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  target_link_options(gust_project_options INTERFACE -fsanitize=address,undefined)
endif()

# Ipopt reference backend target (header in include/gust/mpc/ipopt_reference.hpp).
if(GUST_WITH_IPOPT)
  add_library(gust_ipopt INTERFACE)
  target_link_libraries(gust_ipopt INTERFACE gust PkgConfig::IPOPT)
  target_compile_definitions(gust_ipopt INTERFACE GUST_WITH_IPOPT=1)
endif()

if(GUST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GUST_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(GUST_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# ---------------------------------------------------------------------------
# Install: headers, exported target, config + version files (find_package(gust CONFIG)).
if(GUST_INSTALL)
  include(CMakePackageConfigHelpers)
  set(GUST_CMAKE_DIR "${CMAKE_INSTALL_DATADIR}/cmake/gust")
  install(DIRECTORY include/gust DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.hpp")
  install(TARGETS gust EXPORT gustTargets)
  install(EXPORT gustTargets NAMESPACE gust:: DESTINATION ${GUST_CMAKE_DIR})
  configure_package_config_file(cmake/gustConfig.cmake.in
    "${CMAKE_CURRENT_BINARY_DIR}/gustConfig.cmake"
    INSTALL_DESTINATION ${GUST_CMAKE_DIR})
  # Header-only: the package is architecture independent.
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/gustConfigVersion.cmake"
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/gustConfig.cmake"
                "${CMAKE_CURRENT_BINARY_DIR}/gustConfigVersion.cmake"
          DESTINATION ${GUST_CMAKE_DIR})
  install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/gust)
endif()
