# Benchmark programs (not tests).

# Disturbance EKF/UKF predict+update timing and callgrind instruction counts (issue 4).
add_executable(gust_bench_estimation bench_estimation.cpp)
target_link_libraries(gust_bench_estimation PRIVATE gust::gust gust_project_options)
