# bench: sph-bench, the Google Benchmark driver. The study planning, the runner and the atomic
# results file live in a library so that sph-tests can check them directly (tests/cli/bench_cli.cmake
# links it into sph-tests). Like cli/, it stands on core and the backend registry only.
add_library(sph_bench_driver STATIC arguments.cpp output.cpp partial.cpp runner.cpp study.cpp summary.cpp)
target_link_libraries(sph_bench_driver PUBLIC sph_core benchmark::benchmark PRIVATE sph_warnings)

add_executable(sph-bench main.cpp)
target_link_libraries(sph-bench PRIVATE sph_bench_driver CLI11::CLI11 sph_all_backends sph_omp_defaults sph_warnings)
