# Fails when a Catch2 test-case name contains ';', '[' or ']'. catch_discover_tests turns the
# names into a CMake list, where ';' splits a name and an unbalanced bracket merges the names
# after it; either way CTest gets entries that match no test case and "pass" without running
# anything. Usage: cmake -DEXE=<test executable> -P check_test_names.cmake
execute_process(COMMAND "${EXE}" --list-test-names-only "*"
                OUTPUT_VARIABLE names RESULT_VARIABLE rc)
# Catch2 v2 exits with the number of test cases it listed.
if(NOT rc MATCHES "^[0-9]+$")
  message(FATAL_ERROR "${EXE} --list-test-names-only failed: ${rc}")
endif()
string(REPLACE "\n" " | " shown "${names}")
foreach(ch ";" "[" "]")
  string(FIND "${names}" "${ch}" at)
  if(NOT at EQUAL -1)
    message(FATAL_ERROR "a test-case name contains '${ch}', which CTest cannot run: ${shown}")
  endif()
endforeach()
