# Tests: Catch2 v2 through CTest. Catch2's main is compiled once (object library) and linked
# into one executable per area (tests/<area>/test_*.cpp), which keeps the number of
# Eigen-heavy links low on a 2-core CI machine. Test cases tagged [.soak] are hidden from the
# default run and registered under the CTest label "soak" (run with `ctest -L soak`).
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(gust_test_helpers INTERFACE)
target_include_directories(gust_test_helpers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(gust_test_helpers INTERFACE
  GUST_ENABLE_ASSERTS=1
  GUST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GUST_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

# Catch2's runner is not code under test: it is compiled once, without optimisation or
# sanitizers (under ASan at -O1 it alone took two minutes), and linked into every area.
add_library(gust_catch_main OBJECT catch_main.cpp)
target_link_libraries(gust_catch_main PRIVATE Catch2::Catch2 gust::gust gust_test_helpers)
target_compile_options(gust_catch_main PRIVATE -O0 -g0)
add_library(gust_alloc_counter OBJECT helpers/alloc_counter.cpp)
target_link_libraries(gust_alloc_counter PRIVATE gust::gust gust_project_options gust_test_helpers)


# gust_add_test_area(<area> [UNITY] [LIBS ...]) builds tests/<area>/test_*.cpp into gust_tests_<area>.
# UNITY compiles the area's files as one translation unit: worth it where they instantiate the
# same filters and simulator (estimation, sim: about half the CPU time of separate files), not
# where each file instantiates something else (model, mpc: no gain, and one slow, large unit).
# Files of a UNITY area must not reuse a name at namespace scope (anonymous namespaces included).
function(gust_add_test_area area)
  cmake_parse_arguments(ARG "UNITY" "" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/test_*.cpp)
  if(NOT sources)
    return()
  endif()
  set(exe gust_tests_${area})
  add_executable(${exe} ${sources} $<TARGET_OBJECTS:gust_catch_main> $<TARGET_OBJECTS:gust_alloc_counter>)
  target_link_libraries(${exe} PRIVATE gust::gust gust_project_options gust_test_helpers
                                       Catch2::Catch2 ${ARG_LIBS})
  if(ARG_UNITY)
    set_target_properties(${exe} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  endif()
  catch_discover_tests(${exe} TEST_PREFIX "${area}/" TEST_SPEC "~[.soak]")
  add_test(NAME ${area}/meta/test_case_names_are_ctest_safe
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${exe}> -P ${CMAKE_CURRENT_SOURCE_DIR}/check_test_names.cmake)
  set(has_soak OFF)
  foreach(src IN LISTS sources)
    file(STRINGS ${src} soak_lines REGEX "\\[\\.soak\\]")
    if(soak_lines)
      set(has_soak ON)
    endif()
  endforeach()
  if(has_soak)
    catch_discover_tests(${exe} TEST_PREFIX "${area}/soak/" TEST_SPEC "[soak]"
                         PROPERTIES LABELS soak)
  endif()
endfunction()

# The library's includes run only downstream, and an area's detail/ stays inside it.
add_test(NAME meta/include_layering
         COMMAND ${CMAKE_COMMAND} -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake)

gust_add_test_area(core)
gust_add_test_area(geometry)
gust_add_test_area(numerics)
gust_add_test_area(model)
gust_add_test_area(estimation UNITY)
gust_add_test_area(control)
gust_add_test_area(io)
gust_add_test_area(sim UNITY)
if(GUST_WITH_IPOPT)
  gust_add_test_area(mpc LIBS gust_ipopt)
else()
  gust_add_test_area(mpc)
endif()

# The run-time API as flight stacks compile it (PX4/NuttX, ArduPilot/ChibiOS): one executable,
# its sources and Catch2's main built with -fno-exceptions -fno-rtti (Catch2 in its no-exceptions
# mode). A run-time header that needs exceptions fails this build, by design.
set(GUST_NOEXCEPT_FLAGS -fno-exceptions -fno-rtti)
add_library(gust_catch_main_noexcept OBJECT catch_main.cpp)
target_link_libraries(gust_catch_main_noexcept PRIVATE Catch2::Catch2 gust::gust gust_test_helpers)
target_compile_definitions(gust_catch_main_noexcept PRIVATE CATCH_CONFIG_DISABLE_EXCEPTIONS)
target_compile_options(gust_catch_main_noexcept PRIVATE -O0 -g0 ${GUST_NOEXCEPT_FLAGS})
file(GLOB noexcept_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/noexcept/test_*.cpp)
add_executable(gust_tests_noexcept ${noexcept_sources} $<TARGET_OBJECTS:gust_catch_main_noexcept>)
target_link_libraries(gust_tests_noexcept PRIVATE gust::gust gust_project_options gust_test_helpers Catch2::Catch2)
target_compile_definitions(gust_tests_noexcept PRIVATE CATCH_CONFIG_DISABLE_EXCEPTIONS)
target_compile_options(gust_tests_noexcept PRIVATE ${GUST_NOEXCEPT_FLAGS})
catch_discover_tests(gust_tests_noexcept TEST_PREFIX "noexcept/")

# Install gust into a temporary prefix and build + run a consumer with find_package().
if(GUST_INSTALL AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME install/find_package_consumer
           COMMAND ${CMAKE_COMMAND}
                   -DGUST_BINARY_DIR=${PROJECT_BINARY_DIR}
                   -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install/consumer
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
                   -DCONFIG=$<CONFIG>
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run_install_test.cmake)
  set_tests_properties(install/find_package_consumer PROPERTIES TIMEOUT 600)
endif()
