# Command-line behaviour of `sph` that the foundation guarantees.
# sph_cli_test is shared: the backends' CLI files (included after this one) use it too.
function(sph_cli_test name code regex)
  add_test(NAME cli.${name} COMMAND ${SPH_EXPECT} ${code} ${regex} ${ARGN})
endfunction()
function(sph_core_cli_test name code regex)
  add_test(NAME cli.core.${name} COMMAND ${SPH_EXPECT} ${code} ${regex} ${ARGN})
endfunction()

set(sph $<TARGET_FILE:sph>)
set(core_data ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(core_out ${CMAKE_CURRENT_BINARY_DIR}/core_cli)
file(MAKE_DIRECTORY ${core_out})
set(SPH_CHECK_CSV ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_csv.sh)

# The issue's "done when": a CPU run of the paper dam break prints a sane summary and dumps a
# finite CSV with the documented header, one row per particle.
add_test(NAME cli.core.run_paper_dam_break_dump_csv COMMAND ${SPH_CHECK_CSV}
  --expect "^backend +cpu: .*software: CPU numbers"
  --expect "scene +dam_break, preset paper, 2D, N = 2000, spacing 0.03125, h 0.0625, dt 0.0001"
  --expect "steps +200 in [0-9.]+ s \\(cpu_wall\\): [0-9]*[1-9][0-9]*\\.[0-9]+ steps/s"
  --expect "density +mean dev [0-9.]+ %, max dev [0-9.]+ %"
  --expect "energy +kinetic [0-9.e+]+, potential [0-9.e+]+"
  --expect "checks +non-finite 0, outside box 0; stable"
  --csv ${core_out}/dam_break.csv --header "x,y,vx,vy,density,pressure" --rows 2000
  -- ${sph} run --backend cpu --preset paper --scene dam_break --particles 2000 --steps 200
     --dump ${core_out}/dam_break.csv)
# 3D: the header gains z and vz.
add_test(NAME cli.core.run_physical_3d_dump_csv COMMAND ${SPH_CHECK_CSV}
  --expect "preset physical, 3D, N = 500"
  --expect "; stable"
  --csv ${core_out}/cube_3d.csv --header "x,y,z,vx,vy,vz,density,pressure" --rows 500
  -- ${sph} run --backend cpu --preset physical --scene cube_drop_3d --particles 500 --steps 20
     --dump ${core_out}/cube_3d.csv)
sph_core_cli_test(run_paper_dam_break 0 "steps/s"
  -- ${sph} run --backend cpu --preset paper --scene dam_break --particles 500 --steps 20)

# `sph scenes` lists every scene and both presets with their parameters, and the override keys.
add_test(NAME cli.core.scenes_lists_scenes_presets_and_keys COMMAND ${SPH_CHECK_CSV}
  --expect "dam_break +2D, default N 20000"
  --expect "cube_drop +2D, default N 20000"
  --expect "hydrostatic +2D"
  --expect "martin_moyce +2D"
  --expect "dam_break_3d +3D"
  --expect "cube_drop_3d +3D"
  --expect "hydrostatic_3d +3D"
  --expect "paper +spacing 0.01 h 0.02 mass 0.02 rho0 1000 k 2000 mu 3000 g 9806.65 dt 0.0001 walls paper_one_wall"
  --expect "physical +spacing 0.01 h 0.02 mass 0.09856 rho0 1000"
  --expect "Presets: paper .*physical"
  --expect "viscosity_alpha"
  -- ${sph} scenes)
sph_core_cli_test(scenes_json_round_trips 0 "\"name\": \"cube_drop\""
  -- ${sph} scenes --json cube_drop)

# Bad input: exit code 2, one line on stderr naming the problem, no output file left behind.
sph_core_cli_test(particles_zero 2 "particle count must be positive \\(got 0\\)"
  --no-file ${core_out}/zero.csv
  -- ${sph} run --backend cpu --preset paper --scene dam_break --particles 0 --steps 200
     --dump ${core_out}/zero.csv)
sph_core_cli_test(particles_negative 2 "particle count must be positive"
  -- ${sph} run --particles -5 --steps 1)
sph_core_cli_test(particles_not_numeric 2 "'abc' is not a number"
  -- ${sph} run --particles abc --steps 1)
sph_core_cli_test(particles_over_limit 2 "exceeds the limit of 134217728"
  -- ${sph} run --particles 1e9 --steps 1)
sph_core_cli_test(steps_not_numeric 2 "step count: 'ten' is not a number"
  --no-file ${core_out}/steps.csv
  -- ${sph} run --particles 100 --steps ten --dump ${core_out}/steps.csv)
sph_core_cli_test(steps_zero 2 "step count must be positive"
  -- ${sph} run --particles 100 --steps 0)
sph_core_cli_test(unknown_backend 2 "unknown backend 'nope'"
  -- ${sph} run --backend nope --steps 1)
sph_core_cli_test(unknown_scene 2 "unknown scene 'nope'"
  -- ${sph} run --scene nope --steps 1)
sph_core_cli_test(unknown_preset 2 "unknown preset 'nope'"
  -- ${sph} run --preset nope --steps 1)
sph_core_cli_test(paper_preset_in_3d 2 "the paper preset is 2D"
  -- ${sph} run --preset paper --scene dam_break_3d --particles 1000 --steps 1)
sph_core_cli_test(unknown_set_key 2 "unknown parameter 'colour'"
  --no-file ${core_out}/set.csv
  -- ${sph} run --particles 100 --steps 1 --set colour=red --dump ${core_out}/set.csv)
sph_core_cli_test(set_wrong_type 2 "override 'dt' must be a number \\(got \"fast\"\\)"
  -- ${sph} run --particles 100 --steps 1 --set dt=fast)
sph_core_cli_test(set_not_key_value 2 "expected key=value, got 'dt'"
  -- ${sph} run --particles 100 --steps 1 --set dt)
sph_core_cli_test(scene_file_missing 2 "cannot open scene file '.*absent.json'"
  -- ${sph} run --scene ${core_data}/absent.json --steps 1)
sph_core_cli_test(scene_file_malformed 2 "core_malformed_scene.json' is not valid JSON: .*line 6"
  --no-file ${core_out}/malformed.csv
  -- ${sph} run --scene ${core_data}/core_malformed_scene.json --particles 100 --steps 1
     --dump ${core_out}/malformed.csv)
sph_core_cli_test(scene_file_nan 2 "core_nan_scene.json' is not valid JSON: parse error at line 5, .*JSON has no NaN or infinity"
  --no-file ${core_out}/nan.csv
  -- ${sph} run --scene ${core_data}/core_nan_scene.json --particles 100 --steps 1
     --dump ${core_out}/nan.csv)
sph_core_cli_test(scene_file_particle_outside_box 2 "scene 'outside': particle [0-9]+ at y = 1.5 lies outside the box \\[-1, 1\\]"
  --no-file ${core_out}/outside.csv
  -- ${sph} run --scene ${core_data}/core_outside_scene.json --particles 200 --steps 1
     --dump ${core_out}/outside.csv)
# Missing folders are created; a folder that is a file cannot be.
sph_core_cli_test(unwritable_json 2 "is not a folder"
  --no-file ${CMAKE_CURRENT_LIST_DIR}/core_cli.cmake/out.json
  -- ${sph} run --particles 100 --steps 1 --json ${CMAKE_CURRENT_LIST_DIR}/core_cli.cmake/out.json)
sph_core_cli_test(unwritable_dump 2 "cannot write '.*/core_cli.cmake/sub/out.csv': '.*/core_cli.cmake' is not a folder"
  --no-file ${CMAKE_CURRENT_LIST_DIR}/core_cli.cmake/sub/out.csv
  -- ${sph} run --particles 100 --steps 1 --dump ${CMAKE_CURRENT_LIST_DIR}/core_cli.cmake/sub/out.csv)
sph_core_cli_test(dump_is_a_directory 2 "it is a directory"
  -- ${sph} run --particles 100 --steps 1 --dump ${core_out})
sph_core_cli_test(unknown_flag 2 "usage error"
  -- ${sph} run --no-such-flag)

# layout=authors: the paper programs' own lattice at any N; past N = 20100 its rows lie above the
# box: kept, named in one warning line, judged apart by the blow-up detector (the run succeeds).
add_test(NAME cli.core.run_authors_layout_keeps_particles_outside_the_box COMMAND ${SPH_CHECK_CSV}
  --expect "^sph: warning: layout=authors: 100 of 20200 particles start outside the box \\(above the top wall\\)"
  --expect "N = 20200, spacing 0.01, h 0.02, dt 0.0001"
  --expect "; stable"
  --expect "100 particles started outside the box \\(judged apart\\), 0 of them non-finite now"
  -- ${sph} run --backend cpu --scene dam_break --set layout=authors --particles 20200 --steps 2 --neighbour grid)
sph_core_cli_test(authors_layout_other_scene 2 "layout=authors is the paper programs' own lattice of their two scenes, dam_break and cube_drop. scene 'hydrostatic' is neither"
  -- ${sph} run --backend cpu --scene hydrostatic --set layout=authors --particles 100 --steps 1)
sph_core_cli_test(authors_layout_physical 2 "layout=authors .* needs --preset paper"
  -- ${sph} run --backend cpu --preset physical --set layout=authors --particles 100 --steps 1)
