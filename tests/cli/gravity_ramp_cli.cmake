# The gravity ramp's key (--set gravity_ramp=SECONDS) and the hydrostatic study's ramp setting
# (--ringing-ramp-periods): a bad value is one line on stderr, exit code 2 and no results file;
# a good one runs and is recorded in the results' configuration.
set(sph $<TARGET_FILE:sph>)
set(bench $<TARGET_FILE:sph-bench>)
set(ramp_out ${CMAKE_CURRENT_BINARY_DIR}/gravity_ramp_cli)
file(MAKE_DIRECTORY ${ramp_out})
function(sph_ramp_test name code regex)
  add_test(NAME cli.gravity_ramp.${name} COMMAND ${SPH_EXPECT} ${code} ${regex} ${ARGN})
endfunction()
set(ramp_run ${sph} run --backend cpu --preset physical --scene hydrostatic --particles 200 --steps 2)

sph_ramp_test(negative 2 "gravity_ramp \\(the gravity ramp's duration in s\\) must not be negative \\(got -0.5\\)"
  --no-file ${ramp_out}/negative.json
  -- ${ramp_run} --set gravity_ramp=-0.5 --json ${ramp_out}/negative.json)
sph_ramp_test(not_a_number 2 "override 'gravity_ramp' must be a number \\(got \"nan\"\\)"
  --no-file ${ramp_out}/nan.json
  -- ${ramp_run} --set gravity_ramp=nan --json ${ramp_out}/nan.json)
sph_ramp_test(infinite 2 "override 'gravity_ramp' must be a number \\(got \"inf\"\\)"
  -- ${ramp_run} --set gravity_ramp=inf)
sph_ramp_test(beyond_the_step_count 2 "gravity_ramp 1000000 s is .* time steps .*the kernels count at most 16777215 steps"
  -- ${ramp_run} --set gravity_ramp=1e6)
sph_ramp_test(bench_negative 2 "must not be negative \\(got -1\\)"
  --no-file ${ramp_out}/bench.json
  -- ${bench} --backends cpu --preset physical --scene hydrostatic --sweep particles --counts 100 --mode compute
     --benchmark_min_time=0.01 --set gravity_ramp=-1 --benchmark_out=${ramp_out}/bench.json)
sph_ramp_test(validate_negative_periods 2 "--ringing-ramp-periods: '-1' is outside \\[0, 1000000\\]"
  --no-file ${ramp_out}/hydrostatic.json
  -- ${sph} validate hydrostatic --scenes hydrostatic -n 200 --ringing-ramp-periods -1 --out ${ramp_out})
sph_ramp_test(accepted 0 "\"gravity_ramp\": 0.00999999977"
  -- sh -c "${sph} run --backend cpu --preset physical --scene hydrostatic --particles 200 --steps 5 --set gravity_ramp=0.01 --json - 2>/dev/null")
sph_ramp_test(validate_ramp_past_the_window 2 "--ringing-ramp-periods 8 is a gravity ramp of 0.7[0-9]* s for 'hydrostatic'. it must end before the ringing's window"
  --no-file ${ramp_out}/hydrostatic.json
  -- ${sph} validate hydrostatic --scenes hydrostatic -n 200 --ringing-time 0.5 --out ${ramp_out})
