# bench: sph-bench, the Google Benchmark driver. The study planning, the runner and the atomic
# results file live in a library so that sph-tests can check them directly (tests/cli/bench_cli.cmake
# links it into sph-tests).
add_library(sph_bench_driver STATIC arguments.cpp output.cpp partial.cpp runner.cpp study.cpp summary.cpp)
target_link_libraries(sph_bench_driver PUBLIC sph_core sph_cli_options benchmark::benchmark
                                       PRIVATE sph_warnings)

add_executable(sph-bench main.cpp)
target_link_libraries(sph-bench PRIVATE sph_bench_driver sph_cli_options sph_all_backends sph_omp_defaults sph_warnings)
