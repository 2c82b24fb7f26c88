# A user's first hour: --version, the program's name in --help, installation onto PATH, progress
# of `sph run`, both spellings of neighbour, the OpenMP wait policy, the report scripts under a
# python3 without matplotlib, the sweep's closing summary and its clock labels.
set(u_sph $<TARGET_FILE:sph>)
set(u_bench $<TARGET_FILE:sph-bench>)
set(u_cli ${CMAKE_CURRENT_SOURCE_DIR}/cli)
set(u_fixture ${CMAKE_CURRENT_SOURCE_DIR}/data/bench_fixture_software.json)
set(u_version "[0-9]+\\.[0-9]+\\.[0-9]+ \\(commit ([0-9a-f]+(-dirty)?|unknown), [A-Za-z+]+ build\\)$")

add_test(NAME cli.usability.sph_version COMMAND ${SPH_EXPECT} 0 "^sph ${u_version}" -- ${u_sph} --version)
add_test(NAME cli.usability.bench_version COMMAND ${SPH_EXPECT} 0 "^sph-bench ${u_version}" -- ${u_bench} --version)
add_test(NAME cli.usability.bench_help_names_program COMMAND ${SPH_EXPECT} 0 "^Usage: sph-bench \\[OPTIONS\\]"
  -- ${u_bench} --help)
# cmake --install into a fresh prefix: sph, sph-bench and the scripts' links on PATH.
add_test(NAME cli.usability.install_puts_commands_on_path
  COMMAND ${u_cli}/install.sh ${CMAKE_BINARY_DIR} ${u_fixture})

# The wait policy libgomp ends up with (OMP_DISPLAY_ENV prints it): passive when the environment
# names none (ctest's presets set one: removed here), the user's when it does.
add_test(NAME cli.usability.omp_wait_policy_passive_by_default COMMAND ${SPH_EXPECT} 0 "OMP_WAIT_POLICY = 'PASSIVE'"
  -- env -u OMP_WAIT_POLICY OMP_DISPLAY_ENV=true ${u_sph} --version)
add_test(NAME cli.usability.omp_wait_policy_bench_passive_by_default COMMAND ${SPH_EXPECT} 0
  "OMP_WAIT_POLICY = 'PASSIVE'" -- env -u OMP_WAIT_POLICY OMP_DISPLAY_ENV=true ${u_bench} --version)
add_test(NAME cli.usability.omp_wait_policy_user_choice_kept COMMAND ${SPH_EXPECT} 0 "OMP_WAIT_POLICY = 'ACTIVE'"
  -- env OMP_WAIT_POLICY=active OMP_DISPLAY_ENV=true ${u_sph} --version)

# neighbour and neighbor: one key for --set (the default mode is brute, so grid shows it took),
# one flag for --neighbour.
add_test(NAME cli.usability.set_neighbour_spelling COMMAND ${SPH_EXPECT} 0 "neighbour grid, wg 128"
  -- ${u_sph} run --backend cpu -n 500 --steps 5 --set neighbour=grid)
add_test(NAME cli.usability.set_neighbor_spelling COMMAND ${SPH_EXPECT} 0 "neighbour grid, wg 128"
  -- ${u_sph} run --backend cpu -n 500 --steps 5 --set neighbor=grid)
add_test(NAME cli.usability.bench_neighbor_flag COMMAND ${SPH_EXPECT} 0 "^cpu/dam_break/grid/n:500/wg:128/mode:compute$"
  -- ${u_bench} --backends cpu --sweep particles -n 500 --mode compute --neighbor grid --benchmark_list_tests)
add_test(NAME cli.usability.bench_set_neighbour_is_sweep_axis COMMAND ${SPH_EXPECT} 2
  "--set neighbor is a sweep axis here: use --neighbour"
  -- ${u_bench} --backends cpu --sweep particles -n 500 --set neighbour=grid)

# The paper preset's density deviation is explained where it is printed.
add_test(NAME cli.usability.paper_density_explained COMMAND ${SPH_EXPECT} 0
  "expected for this model: its 3D kernel constants in 2D make even the initial lattice about 12.5 rho0"
  -- ${u_sph} run --backend cpu --preset paper -n 500 --steps 5)

# ... and only there: the physical preset's kernels are normalised, its deviation is small.
add_test(NAME cli.usability.physical_density_not_explained COMMAND sh -c
  "out=$(\"$0\" run --backend cpu --preset physical -n 500 --steps 5) && echo \"$out\" | grep -q '^density' && ! echo \"$out\" | grep -q 'expected for this model'"
  ${u_sph})
if(SPH_SANITIZE)
  set(u_progress_steps 40)  # a few times slower: about as long as the release build's 150
else()
  set(u_progress_steps 150)
endif()
add_test(NAME cli.usability.run_progress COMMAND ${u_cli}/progress.sh ${u_sph} ${u_progress_steps})
set_tests_properties(cli.usability.run_progress PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME cli.usability.scripts_without_matplotlib
  COMMAND ${u_cli}/python_without_module.sh ${PROJECT_SOURCE_DIR}/scripts ${u_fixture})
add_test(NAME cli.usability.bench_summary_line COMMAND ${u_cli}/summary.sh ${u_bench})

# A time series for ParaView: CSV and VTK XML files every K steps and a .pvd collection.
add_test(NAME cli.usability.run_series COMMAND ${u_cli}/series.sh ${u_sph})
add_test(NAME cli.usability.series_dump_every_needs_series COMMAND ${SPH_EXPECT} 2 "--dump-every needs --series DIR"
  -- ${u_sph} run --backend cpu -n 100 --steps 5 --dump-every 2)
add_test(NAME cli.usability.series_dump_every_positive COMMAND ${SPH_EXPECT} 2 "--dump-every"
  -- ${u_sph} run --backend cpu -n 100 --steps 5 --series ${CMAKE_CURRENT_BINARY_DIR}/never_written --dump-every 0)
# --series names a folder: stdout and an existing file are refused before anything runs, and the
# file is left as it was.
add_test(NAME cli.usability.series_not_stdout COMMAND ${SPH_EXPECT} 2 "--series is a folder, not stdout"
  -- ${u_sph} run --backend cpu -n 100 --steps 5 --series -)
add_test(NAME cli.usability.series_not_a_file COMMAND ${SPH_EXPECT} 2 "--series: .*usability_cli.cmake exists and is not a folder"
  -- ${u_sph} run --backend cpu -n 100 --steps 5 --series ${CMAKE_CURRENT_LIST_DIR}/usability_cli.cmake)
