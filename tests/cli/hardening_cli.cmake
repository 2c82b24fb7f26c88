# Bad input across the three commands (issue 9): `sph run`, `sph-bench` and `sph validate` each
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
set(no_spirv env SPH_GL_PRETEND_NO_SPIRV=1)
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
sph_hardening_test(validate_workgroup_zero 2 "work-group size must be a power of two \\(got 0\\)"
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
set_tests_properties(cli.hardening.run_beyond_device_memory cli.hardening.bench_beyond_device_memory
                     cli.hardening.validate_beyond_device_memory PROPERTIES SKIP_RETURN_CODE 77)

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
