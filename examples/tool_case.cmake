# CTest cases that run a command-line tool and check its exit status, output and files
# (check_tool.cmake), shared by tool_tests.cmake and replay_tests.cmake; gust_fit_rotor_map's
# cases (CMakeLists.txt) forward their options the same way.

# gust_forward_options(<list> KEY:VAR...): appends -D<VAR>=<value of C_<KEY>> to <list> for each
# option the calling function was given (a macro: it reads the caller's parsed C_ variables).
macro(gust_forward_options out)
  foreach(pair ${ARGN})
    string(REPLACE ":" ";" kv ${pair})
    list(GET kv 0 key)
    list(GET kv 1 var)
    if(DEFINED C_${key})
      list(APPEND ${out} "-D${var}=${C_${key}}")
    endif()
  endforeach()
endmacro()

# gust_tool_case(<tool> <name> CODE <exit status> [ARGS a|b] [OUT text] [ERR text] [FILE path])
function(gust_tool_case tool name)
  cmake_parse_arguments(C "" "CODE;ARGS;OUT;ERR;FILE" "" ${ARGN})
  set(defs -DEXE=$<TARGET_FILE:${tool}> -DEXPECT_CODE=${C_CODE})
  gust_forward_options(defs ARGS:ARGS OUT:EXPECT_OUT ERR:EXPECT_ERR FILE:EXPECT_FILE)
  add_test(NAME examples/${tool}/${name} COMMAND ${CMAKE_COMMAND} ${defs} -P ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/check_tool.cmake)
endfunction()
