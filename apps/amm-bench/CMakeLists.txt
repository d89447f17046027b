# amm-bench: one Google Benchmark binary. filter_bench.cpp holds main() and the
# filter-vs-MRPT comparison; the sonar and smoother benchmarks join the same
# binary when their sources exist (they must not define main()).
set(AMM_BENCH_SOURCES filter_bench.cpp em_bench.cpp laser_bench.cpp)
set(AMM_BENCH_LIBS amm_filter amm_sensors amm_em amm_sim benchmark::benchmark
  mrpt::slam mrpt::maps mrpt::obs mrpt::poses mrpt::random)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/smoother_bench.cpp)
  list(APPEND AMM_BENCH_SOURCES smoother_bench.cpp)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sonar_bench.cpp AND TARGET amm_sonar)
  list(APPEND AMM_BENCH_SOURCES sonar_bench.cpp)
  list(APPEND AMM_BENCH_LIBS amm_sonar)
endif()

add_executable(amm-bench ${AMM_BENCH_SOURCES})
target_link_libraries(amm-bench PRIVATE ${AMM_BENCH_LIBS})
target_compile_definitions(amm-bench PRIVATE
  AMM_SOURCE_DIR="${AMM_SOURCE_DIR}" AMM_DATASETS_DIR="${AMM_DATASETS_DIR}")

# Smoke test only: checks that the binary runs, times nothing meaningful.
add_test(NAME amm_bench_smoke
  COMMAND amm-bench --benchmark_filter=BM_FilterOurs/N:500/ --benchmark_min_time=0.01 --amm_no_sanity)
set_tests_properties(amm_bench_smoke PROPERTIES LABELS "bench" TIMEOUT 120)
