# Command-line behaviour of `sph` that the foundation guarantees.
function(sph_cli_test name code regex)
  add_test(NAME cli.${name} COMMAND ${SPH_EXPECT} ${code} ${regex} ${ARGN})
endfunction()

sph_cli_test(run_paper_dam_break 0 "steps/s"
  -- $<TARGET_FILE:sph> run --backend cpu --preset paper --scene dam_break --particles 500 --steps 20)
sph_cli_test(particles_zero 2 "particle count must be positive"
  -- $<TARGET_FILE:sph> run --particles 0 --steps 1)
sph_cli_test(particles_negative 2 "particle count must be positive"
  -- $<TARGET_FILE:sph> run --particles -5 --steps 1)
sph_cli_test(particles_not_numeric 2 "'abc' is not a number"
  -- $<TARGET_FILE:sph> run --particles abc --steps 1)
sph_cli_test(unknown_backend 2 "unknown backend 'nope'"
  -- $<TARGET_FILE:sph> run --backend nope --steps 1)
sph_cli_test(unknown_scene 2 "unknown scene 'nope'"
  -- $<TARGET_FILE:sph> run --scene nope --steps 1)
sph_cli_test(unknown_preset 2 "unknown preset 'nope'"
  -- $<TARGET_FILE:sph> run --preset nope --steps 1)
sph_cli_test(unwritable_output 2 "does not exist"
  --no-file /nonexistent-dir/out.json
  -- $<TARGET_FILE:sph> run --particles 100 --steps 1 --json /nonexistent-dir/out.json)
sph_cli_test(unknown_flag 2 "usage error"
  -- $<TARGET_FILE:sph> run --no-such-flag)
