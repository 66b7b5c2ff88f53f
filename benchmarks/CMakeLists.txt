# Benchmark programs (not tests).
include(CheckIncludeFileCXX)
check_include_file_cxx("valgrind/callgrind.h" GUST_HAVE_CALLGRIND_H)

# Structured QP solver (MPC-like QPs, timing table and a callgrind mode).
add_executable(gust_bench_qp bench_qp.cpp)
target_link_libraries(gust_bench_qp PRIVATE gust::gust gust_project_options)
target_include_directories(gust_bench_qp PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(gust_bench_qp PRIVATE -O3)
if(GUST_HAVE_CALLGRIND_H)
  target_compile_definitions(gust_bench_qp PRIVATE GUST_HAVE_CALLGRIND_H=1)
endif()

# Nonlinear MPC: RTI and full SQP per-call cost, N scaling, Ipopt ratio.
add_executable(gust_bench_mpc bench_mpc.cpp)
target_link_libraries(gust_bench_mpc PRIVATE gust::gust gust_project_options)
target_compile_options(gust_bench_mpc PRIVATE -O3)
if(GUST_WITH_IPOPT)
  target_link_libraries(gust_bench_mpc PRIVATE gust_ipopt)
endif()
if(GUST_HAVE_CALLGRIND_H)
  target_compile_definitions(gust_bench_mpc PRIVATE GUST_HAVE_CALLGRIND_H=1)
endif()

# Disturbance EKF/UKF predict+update timing and callgrind instruction counts (issue 4).
add_executable(gust_bench_estimation bench_estimation.cpp)
target_link_libraries(gust_bench_estimation PRIVATE gust::gust gust_project_options)
