# Benchmark programs (not tests).

# The MPC benchmark needs the structured QP solver (include/gust/mpc/qp/, branch qp).
if(EXISTS ${PROJECT_SOURCE_DIR}/include/gust/mpc/qp/qp.hpp OR GUST_BENCH_MPC_FORCE)
  add_executable(gust_bench_mpc bench_mpc.cpp)
  target_link_libraries(gust_bench_mpc PRIVATE gust::gust gust_project_options)
  target_compile_options(gust_bench_mpc PRIVATE -O3)
  if(GUST_WITH_IPOPT)
    target_link_libraries(gust_bench_mpc PRIVATE gust_ipopt)
  endif()
endif()
