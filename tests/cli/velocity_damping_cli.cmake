# The velocity damping's key (--set velocity_damping=RATE) and the hydrostatic study's damping
# settings (--ringing-damping-rate, --ringing-damping-alpha): a bad value is one line on stderr,
# exit code 2 and no results file; a good one runs and is recorded in the results' configuration.
set(sph $<TARGET_FILE:sph>)
set(drag_out ${CMAKE_CURRENT_BINARY_DIR}/velocity_damping_cli)
file(MAKE_DIRECTORY ${drag_out})
function(sph_drag_test name code regex)
  add_test(NAME cli.velocity_damping.${name} COMMAND ${SPH_EXPECT} ${code} ${regex} ${ARGN})
endfunction()
set(drag_run ${sph} run --backend cpu --preset physical --scene hydrostatic --particles 200 --steps 2)

sph_drag_test(negative 2 "velocity_damping \\(the velocity's damping rate in 1/s\\) must not be negative \\(got -3\\)"
  --no-file ${drag_out}/negative.json
  -- ${drag_run} --set velocity_damping=-3 --json ${drag_out}/negative.json)
sph_drag_test(reverses_the_velocity 2 "velocity_damping 1000000000 /s times the time step dt = .* it must be below 1"
  -- ${drag_run} --set velocity_damping=1e9)
sph_drag_test(accepted 0 "\"velocity_damping\": 12.5"
  -- sh -c "${sph} run --backend cpu --preset physical --scene hydrostatic --particles 200 --steps 5 --set velocity_damping=12.5 --json - 2>/dev/null")
sph_drag_test(validate_bad_rate 2 "--ringing-damping-rate: 'fast' is not"
  --no-file ${drag_out}/hydrostatic.json
  -- ${sph} validate hydrostatic --scenes hydrostatic -n 200 --ringing-damping-rate fast --out ${drag_out})
sph_drag_test(validate_bad_alpha 2 "--ringing-damping-alpha must be own, efolds or a positive number"
  --no-file ${drag_out}/hydrostatic.json
  -- ${sph} validate hydrostatic --scenes hydrostatic -n 200 --ringing-damping-alpha 0 --out ${drag_out})
