# Example programs (added by later stages).

# Fits the voltage-dependent rotor maps (paper §II-B) to a thrust-stand CSV.
add_executable(gust_fit_rotor_map gust_fit_rotor_map.cpp)
target_link_libraries(gust_fit_rotor_map PRIVATE gust::gust gust_project_options)

if(GUST_BUILD_TESTS AND NOT CMAKE_CROSSCOMPILING)
  # The real RCbenchmark sample fits (exit 0) and the map file is written.
  set(fit_dir ${CMAKE_CURRENT_BINARY_DIR}/fit_rotor_map_test)
  add_test(NAME examples/gust_fit_rotor_map/real_sample
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:gust_fit_rotor_map>
                   -DINPUT=${PROJECT_SOURCE_DIR}/tests/data/thrust-stand/rcbenchmark-steps-1s.csv
                   -DARGS=--command-range|0:0.8 -DOUTPUT=${fit_dir}/fitted_map.csv
                   -DEXPECT_CODE=0 "-DEXPECT_OUT=thrust: n = 1601, RMS = "
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_fit_rotor_map.cmake)
  # A malformed file: exit 1 and a message naming line and column.
  file(MAKE_DIRECTORY ${fit_dir})
  file(WRITE ${fit_dir}/ragged.csv "command,voltage,thrust\n0,12,0\n0.5,12\n1,12,5\n")
  add_test(NAME examples/gust_fit_rotor_map/malformed
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:gust_fit_rotor_map>
                   -DINPUT=${fit_dir}/ragged.csv -DEXPECT_CODE=1
                   "-DEXPECT_ERR=ragged.csv:3:3: ragged row"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_fit_rotor_map.cmake)
  # Bad usage: exit 2.
  add_test(NAME examples/gust_fit_rotor_map/usage
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:gust_fit_rotor_map>
                   -DINPUT=${fit_dir}/ragged.csv -DARGS=--pwm-range|2000 -DEXPECT_CODE=2
                   "-DEXPECT_ERR=--pwm-range needs MIN:MAX"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_fit_rotor_map.cmake)
endif()

# Runs one of the paper's scenarios in the simulator and writes the CSV log.
add_executable(gust_sim gust_sim.cpp)
target_include_directories(gust_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gust_sim PRIVATE gust::gust gust_project_options)

# The main demo: landings through 3/10/12 m/s gusts, each controller with and without compensation.
add_executable(gust_demo gust_demo.cpp)
target_include_directories(gust_demo PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(gust_demo PRIVATE GUST_DEMO_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/gust_demo_out")
target_link_libraries(gust_demo PRIVATE gust::gust gust_project_options)

# The paper's weight-drop experiment: EKF/UKF force and torque estimates vs truth (CSV + SVG).
add_executable(gust_weight_drop gust_weight_drop.cpp)
target_include_directories(gust_weight_drop PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gust_weight_drop PRIVATE gust::gust gust_project_options)
