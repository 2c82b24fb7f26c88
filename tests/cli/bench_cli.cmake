# sph-bench: its flags and bad input, its results file, and the report tool.
# The bench_*_test.cpp cases in sph-tests check the study planner directly and run the real
# sph-bench binary, so sph-tests links the driver library and knows where the binary is.
target_link_libraries(sph-tests PRIVATE sph_bench_driver)
target_compile_definitions(sph-tests PRIVATE SPH_BENCH_EXE="$<TARGET_FILE:sph-bench>")
add_dependencies(sph-tests sph-bench)

# The report tool runs on Debian's interpreter, which has matplotlib (a pyenv python3 first on
# PATH may not).
set(SPH_SYSTEM_PYTHON /usr/bin/python3)

function(sph_bench_test name code regex)
  add_test(NAME cli.bench.${name} COMMAND ${SPH_EXPECT} ${code} ${regex} ${ARGN})
endfunction()

set(bench $<TARGET_FILE:sph-bench>)
set(tiny --backends cpu --sweep particles --counts 200 --mode compute --batch-ms 1 --benchmark_min_time=0.01)

# Bad input: one clear line on stderr, exit code 2, nothing run, no file written.
sph_bench_test(unknown_backend 2 "unknown backend 'nope' \\(known: cpu"
  -- ${bench} --backends cpu,nope)
sph_bench_test(empty_count_list 2 "particle count: empty list"
  -- ${bench} --backends cpu --sweep particles --counts=)
sph_bench_test(empty_count_entry 2 "empty entry in '5000,,10000'"
  -- ${bench} --backends cpu --sweep particles --counts 5000,,10000)
sph_bench_test(malformed_count 2 "'5k' is not a number"
  -- ${bench} --backends cpu --sweep particles --counts 1000,5k)
sph_bench_test(malformed_range 2 "range '1e4:1e3:x2' does not advance"
  -- ${bench} --backends cpu --sweep particles --counts 1e4:1e3:x2)
sph_bench_test(bad_range_step 2 "is not a range"
  -- ${bench} --backends cpu --sweep particles --counts 1e3:1e4:*2)
sph_bench_test(zero_count 2 "particle count must be positive \\(got 0\\)"
  -- ${bench} --backends cpu --sweep workgroup --particles 0)
sph_bench_test(zero_workgroup 2 "work-group size must be a positive integer \\(got 0\\)"
  -- ${bench} --backends cpu --sweep workgroup --wg 0,64)
sph_bench_test(counts_without_sweep 2 "add --sweep particles or --sweep workgroup"
  -- ${bench} --backends cpu --counts 1000)
sph_bench_test(unknown_sweep 2 "unknown sweep 'sizes'"
  -- ${bench} --backends cpu --sweep sizes)
sph_bench_test(unknown_mode 2 "unknown mode 'render'"
  -- ${bench} --backends cpu --mode compute,render)
sph_bench_test(unknown_neighbour 2 "unknown neighbour mode 'octree'"
  -- ${bench} --backends cpu --neighbour brute,octree)
sph_bench_test(sweep_axis_override 2 "is a sweep axis here: use --wg"
  -- ${bench} --backends cpu --set workgroup_size=64)
sph_bench_test(unknown_override 2 "unknown parameter 'nope'"
  -- ${bench} --backends cpu --set nope=1)
sph_bench_test(count_over_limit 2 "particle count 1000000000 exceeds the limit"
  -- ${bench} --backends cpu --sweep particles --counts 1e9)
# Missing folders are created; a folder that is a file cannot be.
sph_bench_test(unwritable_output 2 "cannot write '.*/bench_cli.cmake/out.json': '.*/bench_cli.cmake' is not a folder"
  --no-file ${CMAKE_CURRENT_LIST_DIR}/bench_cli.cmake/out.json
  -- ${bench} ${tiny} --benchmark_out=${CMAKE_CURRENT_LIST_DIR}/bench_cli.cmake/out.json)
sph_bench_test(output_is_directory 2 "it is a directory"
  -- ${bench} ${tiny} --benchmark_out=/tmp)
sph_bench_test(unknown_output_format 2 "unknown format 'xml'"
  -- ${bench} ${tiny} --benchmark_out=out.xml --benchmark_out_format=xml)
sph_bench_test(output_without_equals 2 "takes its value after '='"
  -- ${bench} ${tiny} --benchmark_out out.json)
sph_bench_test(unknown_flag 2 "usage error: .*--no-such-flag"
  -- ${bench} --no-such-flag)
sph_bench_test(unknown_benchmark_flag 2 "unknown or malformed Google Benchmark flag: --benchmark_bogus=1"
  -- ${bench} ${tiny} --benchmark_bogus=1)
sph_bench_test(malformed_benchmark_flag 2 "malformed Google Benchmark flag: --benchmark_context=novalue"
  -- ${bench} ${tiny} --benchmark_context=novalue)
sph_bench_test(malformed_benchmark_number 2 "--benchmark_repetitions: 'many' is not a number"
  -- ${bench} ${tiny} --benchmark_repetitions=many)
# Google Benchmark itself answers these with its usage text and exit code 0.
sph_bench_test(unknown_display_format 2 "--benchmark_format: unknown value 'xml'"
  -- ${bench} ${tiny} --benchmark_format=xml)
sph_bench_test(unknown_time_unit 2 "--benchmark_time_unit: unknown value 'ps'"
  -- ${bench} ${tiny} --benchmark_time_unit=ps)
sph_bench_test(filter_matches_nothing 2 "matches none of the 1 planned benchmarks"
  -- ${bench} ${tiny} --benchmark_filter=opengl)
sph_bench_test(malformed_filter 2 "is not a regular expression"
  -- ${bench} ${tiny} --benchmark_filter=\(cpu)

# Help names our flags and Google Benchmark's.
sph_bench_test(help_ours 0 "--sweep"
  -- ${bench} --help)
sph_bench_test(help_google_benchmark 0 "--benchmark_repetitions"
  -- ${bench} --help)
# Listing prints the names and runs nothing.
sph_bench_test(list_default_study 0 "^cpu/dam_break/brute/n:60000/wg:128/mode:frame$"
  -- ${bench} --backends cpu --benchmark_list_tests)
sph_bench_test(list_filtered 0 "^cpu/dam_break/brute/n:20000/wg:1024/mode:compute$"
  -- ${bench} --backends cpu --benchmark_list_tests --benchmark_filter=wg:1024/mode:compute)

# The report tool on the committed fixture (tables, ratios, labels, PNGs): see the script.
add_test(NAME report.fixture
  COMMAND ${SPH_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/test_report.py
          --data ${CMAKE_CURRENT_SOURCE_DIR}/data)

# End to end: a tiny real run on the CPU reference, then the report on its output, so the report
# tool is checked against what sph-bench really writes, not only against the fixture.
set(e2e ${CMAKE_CURRENT_BINARY_DIR}/bench_e2e)
add_test(NAME report.end_to_end.run
  COMMAND ${bench} --backends cpu --sweep workgroup --particles 200,400 --wg 32,64 --mode compute,frame
          --batch-ms 1 --benchmark_min_time=0.01 --benchmark_out=${e2e}.json)
set_tests_properties(report.end_to_end.run PROPERTIES FIXTURES_SETUP bench_e2e)
add_test(NAME report.end_to_end.report
  COMMAND ${SPH_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/test_report.py --real ${e2e}.json)
set_tests_properties(report.end_to_end.report PROPERTIES FIXTURES_REQUIRED bench_e2e)
