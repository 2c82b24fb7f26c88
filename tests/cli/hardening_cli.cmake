# Bad input across the three commands: `sph run`, `sph-bench` and `sph validate` each
# answer with one line on stderr, the README's exit code (2: invalid request, 1: runtime failure)
# and no file left behind. Cases the other tests/cli files already check are not repeated here:
# core_cli.cmake (sph run: unknown backend/scene/preset, N = 0/negative/non-numeric/over the limit,
# malformed/NaN/outside-the-box scene files, unwritable outputs), vulkan_cli.cmake and
# opengl_cli.cmake (no Vulkan device, no GL_ARB_gl_spirv, work-group size over the device limit),
# bench_cli.cmake (sph-bench: unknown backend, N = 0, malformed counts, work-group size 0, unwritable
# output), validate_cli.cmake (unwritable output folder, unknown preset and study). Then the perf
# smoke script's own failure path.
function(sph_hardening_test name code regex)
  add_test(NAME cli.hardening.${name} COMMAND ${SPH_EXPECT} ${code} ${regex} ${ARGN})
endfunction()

set(sph $<TARGET_FILE:sph>)
set(bench $<TARGET_FILE:sph-bench>)
set(hardening_out ${CMAKE_CURRENT_BINARY_DIR}/hardening_cli)
file(MAKE_DIRECTORY ${hardening_out})
set(data ${CMAKE_CURRENT_SOURCE_DIR}/data)
# A scene file without its box (a required field).
set(missing_box ${hardening_out}/missing_box_scene.json)
file(WRITE ${missing_box} "{\"name\": \"no_box\", \"dimension\": 2, \"blocks\": [{\"min\": [-1, -1], \"max\": [0, 0]}]}\n")
set(no_vulkan env VK_ICD_FILENAMES=/nonexistent/sph-no-icd.json VK_DRIVER_FILES=/nonexistent/sph-no-icd.json)
set(no_spirv ${SPH_NO_GL_SPIRV})
set(tiny_bench --sweep particles --mode compute --batch-ms 1 --benchmark_min_time=0.01)

# --- sph run
sph_hardening_test(run_workgroup_zero 2 "work-group size must be a positive integer \\(got 0\\)"
  --no-file ${hardening_out}/wg0.csv
  -- ${sph} run --backend vulkan --wg 0 --particles 100 --steps 1 --dump ${hardening_out}/wg0.csv)
sph_hardening_test(run_workgroup_seven 2 "work-group size must be a power of two \\(got 7\\)"
  --no-file ${hardening_out}/wg7.csv
  -- ${sph} run --backend opengl --wg 7 --particles 100 --steps 1 --dump ${hardening_out}/wg7.csv)
sph_hardening_test(run_scene_missing_field 2 "scene field 'box': missing"
  --no-file ${hardening_out}/nobox.json
  -- ${sph} run --scene ${missing_box} --particles 100 --steps 1 --json ${hardening_out}/nobox.json)

# --- sph-bench
sph_hardening_test(bench_unknown_scene 2 "unknown scene 'nope'"
  -- ${bench} --backends cpu --scene nope ${tiny_bench} --counts 100)
sph_hardening_test(bench_unknown_preset 2 "unknown preset 'nope' \\(known: paper, physical\\)"
  -- ${bench} --backends cpu --preset nope ${tiny_bench} --counts 100)
sph_hardening_test(bench_negative_count 2 "particle count must be positive \\(got -5\\)"
  -- ${bench} --backends cpu ${tiny_bench} --counts -5)
sph_hardening_test(bench_workgroup_seven 2 "work-group size must be a power of two \\(got 7\\)"
  --no-file ${hardening_out}/bench_wg7.json
  -- ${bench} --backends cpu --sweep workgroup --particles 100 --wg 7 --mode compute
     --benchmark_out=${hardening_out}/bench_wg7.json)
sph_hardening_test(bench_scene_malformed 2 "core_malformed_scene.json' is not valid JSON: .*line 6"
  --no-file ${hardening_out}/bench_malformed.json
  -- ${bench} --backends cpu --scene ${data}/core_malformed_scene.json ${tiny_bench} --counts 100
     --benchmark_out=${hardening_out}/bench_malformed.json)
sph_hardening_test(bench_scene_missing_field 2 "scene field 'box': missing"
  -- ${bench} --backends cpu --scene ${missing_box} ${tiny_bench} --counts 100)
sph_hardening_test(bench_scene_nan 2 "JSON has no NaN or infinity"
  -- ${bench} --backends cpu --scene ${data}/core_nan_scene.json ${tiny_bench} --counts 100)
sph_hardening_test(bench_scene_particle_outside_box 2 "scene 'outside': particle [0-9]+ at y = 1.5 lies outside the box"
  -- ${bench} --backends cpu --scene ${data}/core_outside_scene.json ${tiny_bench} --counts 200)
sph_hardening_test(bench_no_vulkan_device 1 "no Vulkan device: the Vulkan loader found no usable driver"
  --no-file ${hardening_out}/bench_novk.json
  -- ${no_vulkan} ${bench} --backends vulkan ${tiny_bench} --counts 100 --benchmark_out=${hardening_out}/bench_novk.json)
sph_hardening_test(bench_no_gl_spirv 1 "lacks GL_ARB_gl_spirv"
  --no-file ${hardening_out}/bench_nospirv.json
  -- ${no_spirv} ${bench} --backends opengl ${tiny_bench} --counts 100 --benchmark_out=${hardening_out}/bench_nospirv.json)
sph_hardening_test(bench_resume_without_output 2 "--resume continues the sweep of a results file"
  -- ${bench} --backends cpu ${tiny_bench} --counts 100 --resume)

# --- sph validate
sph_hardening_test(validate_unknown_backend 2 "unknown backend 'nope' \\(known: cpu, vulkan, opengl\\)"
  --no-file ${hardening_out}/v_backend
  -- ${sph} validate agreement --backends cpu,nope -o ${hardening_out}/v_backend)
sph_hardening_test(validate_unknown_scene 2 "unknown scene 'nope'"
  --no-file ${hardening_out}/v_scene
  -- ${sph} validate dam-break --scene nope -o ${hardening_out}/v_scene)
sph_hardening_test(validate_count_zero 2 "--particles must be positive \\(got 0\\)"
  -- ${sph} validate hydrostatic -n 0 -o ${hardening_out}/v_zero)
sph_hardening_test(validate_count_negative 2 "--particles must be positive \\(got -5\\)"
  -- ${sph} validate hydrostatic -n -5 -o ${hardening_out}/v_negative)
sph_hardening_test(validate_count_not_numeric 2 "--particles: 'abc' is not a number"
  -- ${sph} validate hydrostatic -n abc -o ${hardening_out}/v_abc)
sph_hardening_test(validate_count_over_limit 2 "particle count 1000000000 exceeds the limit"
  --no-file ${hardening_out}/v_huge
  -- ${sph} validate hydrostatic -n 1e9 -o ${hardening_out}/v_huge)
sph_hardening_test(validate_workgroup_zero 2 "work-group size must be a positive integer \\(got 0\\)"
  --no-file ${hardening_out}/v_wg0
  -- ${sph} validate agreement --backends cpu -n 100 --steps 1 --set workgroup_size=0 -o ${hardening_out}/v_wg0)
sph_hardening_test(validate_workgroup_seven 2 "work-group size must be a power of two \\(got 7\\)"
  --no-file ${hardening_out}/v_wg7
  -- ${sph} validate agreement --backends cpu -n 100 --steps 1 --set workgroup_size=7 -o ${hardening_out}/v_wg7)
sph_hardening_test(validate_workgroup_over_limit 1 "work-group size 4096 exceeds this device's limit"
  --no-file ${hardening_out}/v_wgbig
  -- ${sph} validate dam-break -b vulkan -n 100 --t-end 0.1 --set workgroup_size=4096 -o ${hardening_out}/v_wgbig)
sph_hardening_test(validate_scene_malformed 2 "core_malformed_scene.json' is not valid JSON"
  -- ${sph} validate dam-break --scene ${data}/core_malformed_scene.json -o ${hardening_out}/v_malformed)
sph_hardening_test(validate_scene_missing_field 2 "scene field 'box': missing"
  -- ${sph} validate dam-break --scene ${missing_box} -o ${hardening_out}/v_nobox)
sph_hardening_test(validate_scene_nan 2 "JSON has no NaN or infinity"
  -- ${sph} validate dam-break --scene ${data}/core_nan_scene.json -o ${hardening_out}/v_nan)
sph_hardening_test(validate_scene_particle_outside_box 2 "particle [0-9]+ at y = 1.5 lies outside the box"
  --no-file ${hardening_out}/v_outside
  -- ${sph} validate dam-break --scene ${data}/core_outside_scene.json -o ${hardening_out}/v_outside)
sph_hardening_test(validate_no_vulkan_device 1 "no Vulkan device: the Vulkan loader found no usable driver"
  --no-file ${hardening_out}/v_novk
  -- ${no_vulkan} ${sph} validate dam-break -b vulkan -n 100 --t-end 0.1 -o ${hardening_out}/v_novk)
sph_hardening_test(validate_no_gl_spirv 1 "lacks GL_ARB_gl_spirv"
  --no-file ${hardening_out}/v_nospirv
  -- ${no_spirv} ${sph} validate hydrostatic -b opengl -n 100 -o ${hardening_out}/v_nospirv)
# The multi-backend studies skip a backend without a device, but not all of them: then they fail.
sph_hardening_test(validate_agreement_no_backend_starts 1 "none of the backends asked for can run here \\(vulkan: no Vulkan device"
  --no-file ${hardening_out}/v_agree_novk
  -- ${no_vulkan} ${sph} validate agreement -b vulkan -n 100 --steps 1 -o ${hardening_out}/v_agree_novk)
sph_hardening_test(validate_stress_no_backend_starts 1 "none of the backends asked for can run here \\(vulkan: no Vulkan device.*opengl: .*lacks GL_ARB_gl_spirv"
  --no-file ${hardening_out}/v_stress_none
  -- ${no_vulkan} ${no_spirv} ${sph} validate stress -b vulkan,opengl --cases coincident_pair -o ${hardening_out}/v_stress_none)

# --- N beyond the device's memory: lavapipe and llvmpipe bind at most 128 MiB per storage buffer,
# so N = 9e6 (137 MiB of positions) is refused there; on a real GPU it fits, and the tests report
# themselves skipped (exit 77) rather than pass without checking anything.
set(software_only sh -c "$0 devices 2>/dev/null | grep -q llvmpipe || exit 77 && exec \"$@\"" ${sph})
add_test(NAME cli.hardening.run_beyond_device_memory
  COMMAND ${software_only} ${SPH_EXPECT} 1 "N = 9000000 needs a position buffer of 137.3 MiB; this device binds at most 128.0 MiB"
          --no-file ${hardening_out}/huge.csv
          -- ${sph} run --backend vulkan --particles 9e6 --steps 1 --dump ${hardening_out}/huge.csv)
# sph-bench keeps sweeping: the refused case is an error entry that names the reason (exit 0).
add_test(NAME cli.hardening.bench_beyond_device_memory
  COMMAND ${software_only} ${SPH_EXPECT} 0 "ERROR OCCURRED: 'N = 9000000 needs a position buffer of 137.3 MiB"
          -- ${bench} --backends opengl ${tiny_bench} --counts 9e6)
add_test(NAME cli.hardening.validate_beyond_device_memory
  COMMAND ${software_only} ${SPH_EXPECT} 1 "N = 9000000 needs a position buffer of 137.3 MiB"
          --no-file ${hardening_out}/v_memory
          -- ${sph} validate dam-break -b vulkan -n 9e6 --t-end 0.1 -o ${hardening_out}/v_memory)
# The neighbour list (260 bytes a particle in 3D, 132 of them in its first buffer) passes the
# binding limit long before the positions do: at N = 1.1e6 that buffer is 138.5 MiB.
add_test(NAME cli.hardening.run_neighbour_list_beyond_binding_limit
  COMMAND ${software_only} ${SPH_EXPECT} 1
          "N = 1100000 needs a neighbor_list buffer of 138.5 MiB \\(neighbour_list=on: 260 bytes a particle in two buffers\\); this device binds at most 128.0 MiB"
          --no-file ${hardening_out}/list.csv
          -- ${sph} run --backend vulkan --preset physical --scene dam_break_3d -n 1.1e6 --neighbour grid
             --set neighbour_list=on --steps 1 --dump ${hardening_out}/list.csv)
set_tests_properties(cli.hardening.run_beyond_device_memory cli.hardening.bench_beyond_device_memory
                     cli.hardening.validate_beyond_device_memory cli.hardening.run_neighbour_list_beyond_binding_limit
                     PROPERTIES SKIP_RETURN_CODE 77)

# --- The grid options' values: one line, exit 2, before anything runs.
sph_hardening_test(run_grid_cell_out_of_range 2 "grid_cell 4 is out of range \\(at most 3\\)"
  --no-file ${hardening_out}/cell4.csv
  -- ${sph} run --backend vulkan --particles 100 --steps 1 --set grid_cell=4 --dump ${hardening_out}/cell4.csv)
sph_hardening_test(run_grid_cell_without_prune 2 "grid_cell 2 needs grid_prune=true"
  -- ${sph} run --backend opengl --particles 100 --steps 1 --neighbour grid --set grid_cell=2)
sph_hardening_test(bench_grid_cell_fraction 2 "grid_cell must be 1, 2 or 3 \\(got 2.5\\)"
  -- ${bench} --backends cpu ${tiny_bench} --counts 100 --set grid_prune=true --set grid_cell=2.5)
sph_hardening_test(bench_variant_neighbour_list_word 2 "override 'neighbor_list' must be on, off, true or false \\(got \"maybe\"\\)"
  -- ${bench} --backends cpu ${tiny_bench} --counts 100 --variant neighbour_list=maybe)
sph_hardening_test(validate_neighbour_list_continuity 2 "neighbour_list needs the summation density"
  --no-file ${hardening_out}/v_list
  -- ${sph} validate dam-break -b vulkan -n 100 --t-end 0.1 --set neighbour_list=on --set delta=0.1 -o ${hardening_out}/v_list)

# --- scripts/perf_smoke.sh fails (exit 1, a FAIL verdict) when a ratio is not met, and refuses a
# missing baseline; CI runs the passing case itself (.ci/run).
add_test(NAME cli.hardening.perf_smoke_fails_on_a_ratio
  COMMAND ${SPH_EXPECT} 1 "cpu: grid / brute steps/s at N=300 .* FAIL"
          -- env SPH_BENCH=${bench} ${PROJECT_SOURCE_DIR}/scripts/perf_smoke.sh --backends cpu --particles 300
             --grid-factor 1000000 --repetitions 1 --min-time 0.01)
add_test(NAME cli.hardening.perf_smoke_needs_a_baseline
  COMMAND ${SPH_EXPECT} 1 "baseline .* none fits .* FAIL"
          -- env SPH_BENCH=${bench} ${PROJECT_SOURCE_DIR}/scripts/perf_smoke.sh --backends cpu --particles 300
             --grid-factor 0 --repetitions 1 --min-time 0.01)

# ==== Round two: inputs the first round missed ===================================================
set(round2 ${hardening_out}/round2)
file(MAKE_DIRECTORY ${round2})
set(run_tiny run --backend cpu --particles 100 --steps 1)

# --- Deeply nested JSON: refused at parse time (nesting over 64 levels) instead of a stack overflow
# in nlohmann's recursive dump and copies; a huge value in an error is summarised, not echoed.
string(REPEAT "[" 60000 deep_open)
string(REPEAT "]" 60000 deep_close)
file(WRITE ${round2}/deep_scene.json "{\"name\": \"deep\", \"dimension\": ${deep_open}${deep_close}}\n")
sph_hardening_test(json_deep_scene_file 2 "scene file '.*deep_scene.json' is refused: nested deeper than 64 levels"
  -- ${sph} ${run_tiny} --scene ${round2}/deep_scene.json)
sph_hardening_test(json_deep_set_value 2 "parameter 'gravity': nested deeper than 64 levels"
  -- ${sph} ${run_tiny} --set gravity=${deep_open}${deep_close})
sph_hardening_test(json_deep_bench_set 2 "parameter 'gravity': nested deeper than 64 levels"
  -- ${bench} --backends cpu ${tiny_bench} --counts 100 --set gravity=${deep_open}${deep_close})
sph_hardening_test(json_deep_validate_scene 2 "nested deeper than 64 levels"
  -- ${sph} validate dam-break --scene ${round2}/deep_scene.json -o ${round2}/v_deep)
string(REPEAT "0," 99999 many_zeros)
file(WRITE ${round2}/huge_value_scene.json
  "{\"name\": \"huge\", \"dimension\": 2, \"box\": {\"min\": [${many_zeros}0], \"max\": [1, 1]}}\n")
sph_hardening_test(json_huge_value_summarised 2 "scene field 'box.min': expected 2 numbers, got an array of 100000 values$"
  -- ${sph} ${run_tiny} --scene ${round2}/huge_value_scene.json)
file(WRITE ${round2}/duplicate_key_scene.json
  "{\"name\": \"a\", \"dimension\": 2, \"name\": \"b\", \"box\": {\"min\": [-1, -1], \"max\": [1, 1]}}\n")
sph_hardening_test(json_duplicate_key 2 "the key 'name' appears twice in one object"
  -- ${sph} ${run_tiny} --scene ${round2}/duplicate_key_scene.json)

# --- Scene files are regular files of at most 1 GiB: a device would be read until memory runs out,
# a FIFO would block forever. (The FIFO and the sparse 1 GiB file are made at test time.)
sph_hardening_test(scene_is_a_device 2 "scene file '/dev/zero' is not a regular file \\(a character device\\)"
  -- ${sph} ${run_tiny} --scene /dev/zero)
sph_hardening_test(scene_is_a_fifo 2 "scene file '.*scene.fifo.json' is not a regular file \\(a FIFO\\)"
  -- sh -c "rm -f ${round2}/scene.fifo.json && mkfifo ${round2}/scene.fifo.json && exec \"$@\"" sh
     ${sph} ${run_tiny} --scene ${round2}/scene.fifo.json)
sph_hardening_test(scene_over_the_size_limit 2 "is 1073741825 bytes, over the limit of 1073741824"
  -- sh -c "trap 'rm -f ${round2}/huge_scene.json' EXIT && truncate -s 1073741825 ${round2}/huge_scene.json && \"$@\"" sh
     ${sph} ${run_tiny} --scene ${round2}/huge_scene.json)
sph_hardening_test(bench_scene_is_a_device 2 "scene file '/dev/zero' is not a regular file"
  -- ${bench} --backends cpu ${tiny_bench} --counts 100 --scene /dev/zero)
set_tests_properties(cli.hardening.scene_is_a_fifo cli.hardening.scene_is_a_device PROPERTIES TIMEOUT 30)

# --- The CPU-side metrics grid (every check, every backend) is bounded by N: h = 1e-5 in the
# paper's box asked for 4e10 cells (8 GiB of cell starts). Under a 3 GB address-space limit that
# was an allocation failure; now the run is instant. (No limit under the sanitizers, which reserve
# terabytes of address space.)
if(SPH_SANITIZE)
  set(memory_limited)
else()
  set(memory_limited sh -c "ulimit -v 3000000 && exec \"$@\"" sh)
endif()
sph_hardening_test(metrics_grid_bounded_by_n 0 "checks +non-finite 0, outside box 0"
  -- ${memory_limited} ${sph} ${run_tiny} --set h=1e-5)
# Without neighbours the particles fall freely, and how many steps the sweep runs depends on the
# machine's speed (after ~380 steps the fall outruns the detector's bound in units of this h):
# no gravity keeps the run stable at any speed.
sph_hardening_test(metrics_grid_huge_box 0 "cpu/dam_break/brute/n:100/wg:128/mode:compute +[0-9.]+ us .*stable=1"
  -- ${memory_limited} ${bench} --backends cpu ${tiny_bench} --counts 100 --set h=1e-5 --set gravity=0)
set_tests_properties(cli.hardening.metrics_grid_bounded_by_n cli.hardening.metrics_grid_huge_box PROPERTIES TIMEOUT 60)
# An allocation that fails is "out of host memory" (exit 1), not an internal error.
if(NOT SPH_SANITIZE)
  sph_hardening_test(out_of_host_memory 1 "out of host memory"
    -- sh -c "ulimit -v 2000000 && exec \"$@\"" sh ${sph} run --backend cpu --particles 1.3e8 --steps 1)
endif()

# --- Step counts: 64-bit throughout (tests/hardening_steps_test.cpp); counts are exact up to 2^53 - 1.
sph_hardening_test(steps_beyond_exact_doubles 2 "step count: '9007199254740993' is too large"
  -- ${sph} run --backend cpu --particles 100 --steps 9007199254740993)
set_tests_properties(cli.hardening.steps_beyond_exact_doubles PROPERTIES TIMEOUT 30)

# --- Every numeric flag refuses NaN, infinity, out-of-range and absurd values.
sph_hardening_test(bench_batch_ms_nan 2 "--batch-ms: 'nan' is not a number"
  -- ${bench} --backends cpu --sweep particles --counts 100 --batch-ms nan)
sph_hardening_test(bench_settle_ms_nan 2 "--settle-ms: 'nan' is not a number"
  -- ${bench} --backends cpu --sweep particles --counts 100 --settle-ms nan)
sph_hardening_test(bench_settle_ms_negative 2 "--settle-ms: '-5' is outside .0, 600000."
  -- ${bench} --backends cpu --sweep particles --counts 100 --settle-ms -5)
sph_hardening_test(bench_min_time_nan 2 "--benchmark_min_time: 'nan' is not a number"
  -- ${bench} --backends cpu --sweep particles --counts 100 --benchmark_min_time=nan)
sph_hardening_test(bench_min_time_overflow 2 "--benchmark_min_time: '1e309' is not a number"
  -- ${bench} --backends cpu --sweep particles --counts 100 --benchmark_min_time=1e309)
sph_hardening_test(bench_min_time_absurd 2 "--benchmark_min_time: '1e9' must be a number above 0 up to 86400"
  -- ${bench} --backends cpu --sweep particles --counts 100 --benchmark_min_time=1e9)
sph_hardening_test(bench_min_time_from_environment 2 "BENCHMARK_MIN_TIME \\(environment\\): .*'inf' is not a number"
  -- env BENCHMARK_MIN_TIME=inf ${bench} --backends cpu --sweep particles --counts 100)
sph_hardening_test(bench_repetitions_zero 2 "--benchmark_repetitions: '0' must be a whole number from 1"
  --no-file ${round2}/reps0.json
  -- ${bench} --backends cpu ${tiny_bench} --counts 100 --benchmark_repetitions=0 --benchmark_out=${round2}/reps0.json)
sph_hardening_test(bench_repetitions_negative 2 "--benchmark_repetitions: '-1' must be a whole number from 1"
  -- ${bench} --backends cpu ${tiny_bench} --counts 100 --benchmark_repetitions=-1)
sph_hardening_test(validate_t_end_inf 2 "--t-end: 'inf' is not a number"
  -- ${sph} validate dam-break -n 100 --t-end inf -o ${round2}/v_inf)
sph_hardening_test(validate_settle_time_nan 2 "--settle-time: 'nan' is not a number"
  -- ${sph} validate hydrostatic -n 100 --settle-time nan -o ${round2}/v_nan)
sph_hardening_test(validate_samples_absurd 2 "asks for .* samples, more than 1000000"
  -- ${sph} validate dam-break -n 100 --t-end 3.5 --t-sample 1e-300 -o ${round2}/v_samples)
sph_hardening_test(validate_cfl_list_nan 2 "--cfl: 'nan' is not a number"
  -- ${sph} validate cost --cfl 0.5,nan -o ${round2}/v_cfl)
sph_hardening_test(render_fps_nan 2 "--fps: 'nan' is not a number"
  -- ${sph} render --frames ${round2}/r_fps --fps nan)
sph_hardening_test(view_distance_inf 2 "--distance: 'inf' is not a number"
  -- ${sph} view --distance inf)
sph_hardening_test(view_yaw_hex 2 "--yaw: '0x10' is not a number"
  -- ${sph} view --yaw 0x10)

# --- Output paths: one rule everywhere (tests/cli/output_rule.sh; special files are stand-ins made
# in a scratch folder, so a regression can never replace a real device).
foreach(case run_creates_folders run_json_to_stdout run_descriptor_link run_symlink_followed run_fifo
             run_char_device run_disk_full_keeps_old run_long_name bench_creates_folders bench_stdout bench_fifo
             bench_char_device_full bench_disk_full_keeps_old bench_long_name stdout_errors scripts_create_folders)
  add_test(NAME cli.hardening.output.${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/output_rule.sh ${case} ${sph} ${bench} ${SPH_SYSTEM_PYTHON})
  set_tests_properties(cli.hardening.output.${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
endforeach()

# --- --validate, one rule: any message is an error (exit 1) once the results are written, for
# sph run as for sph validate and sph-bench, and for sph-bench also the messages outside every
# benchmark (instance creation, teardown). The Khronos layer's best-practices checks, turned on
# through its own environment variable, give real messages in a normal run.
set(best_practices env VK_LAYER_ENABLES=VK_VALIDATION_FEATURE_ENABLE_BEST_PRACTICES_EXT)
set(expect_tail ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect_tail.sh)
add_test(NAME cli.hardening.run_validate_counts_messages
  COMMAND ${expect_tail} 1 "sph: error: [0-9]+ validation or debug messages? reported \\(above\\): the run is not clean"
          -- ${best_practices} ${sph} run --backend vulkan --particles 100 --steps 1 --validate
             --json ${round2}/run_validate.json)
add_test(NAME cli.hardening.bench_validate_counts_messages_outside_benchmarks
  COMMAND ${expect_tail} 1 "sph-bench: error: [0-9]+ validation/debug message\\(s\\) outside the benchmarks"
          -- ${best_practices} ${bench} --backends vulkan ${tiny_bench} --counts 100 --validate)

# --- A damaged partial file (well-formed JSON, wrong types): exit 2 naming the field.
file(WRITE ${round2}/damaged_planned.json.partial
  "{\"sph_bench_partial\": {\"schema\": 1, \"planned\": \"all\"}, \"benchmarks\": []}\n")
sph_hardening_test(partial_wrong_type_planned 2 "damaged: field 'sph_bench_partial.planned' must be an array of strings"
  -- ${bench} --backends cpu ${tiny_bench} --counts 100 --resume --benchmark_out=${round2}/damaged_planned.json)
file(WRITE ${round2}/damaged_schema.json.partial
  "{\"sph_bench_partial\": {\"schema\": \"1\"}, \"benchmarks\": []}\n")
sph_hardening_test(partial_wrong_type_schema 2 "damaged: field 'sph_bench_partial.schema' must be an integer"
  -- ${bench} --backends cpu ${tiny_bench} --counts 100 --resume --benchmark_out=${round2}/damaged_schema.json)
file(WRITE ${round2}/damaged_run.json.partial
  "{\"sph_bench_partial\": {\"schema\": 1}, \"context\": {\"date\": 5}, \"benchmarks\": [{\"run_name\": 5}]}\n")
sph_hardening_test(partial_wrong_type_context 2 "damaged: field 'context.date' must be a string"
  -- ${bench} --backends cpu ${tiny_bench} --counts 100 --resume --benchmark_out=${round2}/damaged_run.json)

# --- Exit codes of sph-bench (a failed case: tests/bench_run_test.cpp), said in --help.
sph_hardening_test(bench_help_says_exit_codes 0 "1 a benchmark failed \\(it blew up, the device was lost or hung"
  -- ${bench} --help)

# --- Minor: numbers have one strict syntax; an empty value is not the default; a device selector
# that names no device is refused by the CPU reference too; a reversed colour range is refused;
# an out-of-float value is reported as written.
sph_hardening_test(count_empty 2 "--particles: empty value"
  -- sh -c "exec \"$0\" run --backend cpu --particles '' --steps 1" ${sph})
sph_hardening_test(count_hexadecimal 2 "particle count: '0x10' is not a number"
  -- ${sph} run --backend cpu --particles 0x10 --steps 1)
sph_hardening_test(count_leading_space 2 "particle count: ' 100' is not a number"
  -- ${sph} run --backend cpu --particles " 100" --steps 1)
sph_hardening_test(count_trailing_space 2 "particle count: '100 ' is not a number"
  -- ${sph} run --backend cpu --particles "100 " --steps 1)
sph_hardening_test(bench_count_hexadecimal 2 "particle count: '0x10' is not a number"
  -- ${bench} --backends cpu --sweep particles --counts 0x10)
sph_hardening_test(json_path_empty 2 "--json: empty value"
  -- sh -c "exec \"$0\" run --backend cpu --particles 100 --steps 1 --json ''" ${sph})
sph_hardening_test(cpu_device_selector 2 "no cpu device matches --device '99'"
  -- ${sph} ${run_tiny} --device 99)
sph_hardening_test(render_range_reversed 2 "--range takes LOW:HIGH with LOW below HIGH \\(got '5:1'\\)"
  -- ${sph} render --frames ${round2}/r_range --range 5:1)
sph_hardening_test(dt_beyond_float 2 "time step dt = 1e\\+39 is beyond the range of float"
  -- ${sph} ${run_tiny} --set dt=1e39)
sph_hardening_test(dt_below_float 2 "time step dt = 1e-300 is below the smallest positive float"
  -- ${sph} ${run_tiny} --set dt=1e-300)
