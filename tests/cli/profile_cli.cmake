# Per-pass profiles and backend tuning on the command line: `--profile passes` (sph run, sph-bench,
# sph validate cost), `--tune key=value` (sph run) and `--variant key=value,...` (sph-bench). Bad
# values are one line and exit code 2 before anything runs; the tables and counters appear where
# the device has a timer and say so where it has none (llvmpipe's GL timer).
set(profile_sph $<TARGET_FILE:sph>)
set(profile_bench $<TARGET_FILE:sph-bench>)
set(profile_tiny --sweep particles --counts 200 --mode compute --batch-ms 1 --benchmark_min_time=0.01)

sph_cli_test(profile.run_unknown_value 2 "--profile: sometimes not in \\{none,passes\\}"
  -- ${profile_sph} run --particles 100 --steps 2 --profile sometimes)
sph_cli_test(profile.run_unknown_tuning_key 2 "the opengl backend has no tuning key 'gl_sorce' \\(its keys: gl_source"
  -- ${profile_sph} run --backend opengl --particles 100 --steps 2 --tune gl_sorce=glsl)
sph_cli_test(profile.run_tuning_of_the_other_api 2 "the vulkan backend has no tuning key 'gl_source'"
  -- ${profile_sph} run --backend vulkan --particles 100 --steps 2 --tune gl_source=glsl)
sph_cli_test(profile.run_cpu_has_no_tuning 2 "the cpu backend has no tuning key 'vk_barrier' \\(it has none\\)"
  -- ${profile_sph} run --backend cpu --particles 100 --steps 2 --tune vk_barrier=global)
sph_cli_test(profile.run_bad_tuning_value 2 "tuning key 'vk_steps_per_cb' of the vulkan backend: '0' is not an integer from 1 to 4096"
  -- ${profile_sph} run --backend vulkan --particles 100 --steps 2 --tune vk_steps_per_cb=0)
sph_cli_test(profile.run_bad_clear_value 2 "tuning key 'gl_clear' of the opengl backend: 'sometimes' is not one of"
  -- ${profile_sph} run --backend opengl --particles 100 --steps 2 --tune gl_clear=sometimes)
sph_cli_test(profile.run_bad_memory_value 2 "tuning key 'gl_memory' of the opengl backend: 'cuda' is not one of"
  -- ${profile_sph} run --backend opengl --particles 100 --steps 2 --tune gl_memory=cuda)
sph_cli_test(profile.run_memory_with_buffer_hint 2 "gl_memory=vulkan of the opengl backend takes gl_buffer=storage only \\(got gl_buffer=static_draw\\)"
  -- ${profile_sph} run --backend opengl --particles 100 --steps 2 --tune gl_memory=vulkan --tune gl_buffer=static_draw)
sph_cli_test(profile.run_vulkan_memory 0 "steps +5 in"
  -- ${profile_sph} run --backend opengl --preset physical --particles 300 --neighbour grid --steps 5 --tune gl_memory=vulkan)
# gl_memory=vulkan where it cannot run: one line and exit 1. The context without
# GL_EXT_memory_object_fd (Mesa's override, Mesa's EGL vendor alone as for SPH_NO_GL_SPIRV), and a
# Vulkan loader offered only a driver that finds no device here (Intel's, where Mesa installed it),
# so no Vulkan device matches the context's UUIDs.
set(no_memory_fd env MESA_EXTENSION_OVERRIDE=-GL_EXT_memory_object_fd)
if(SPH_MESA_EGL_VENDOR)
  list(APPEND no_memory_fd __EGL_VENDOR_LIBRARY_FILENAMES=${SPH_MESA_EGL_VENDOR})
endif()
sph_cli_test(profile.run_vulkan_memory_without_the_extension 1
  "gl_memory=vulkan needs GL_EXT_memory_object_fd, which this OpenGL context \\(llvmpipe"
  -- ${no_memory_fd} ${profile_sph} run --backend opengl --particles 100 --steps 2 --tune gl_memory=vulkan)
find_file(SPH_NO_DEVICE_VULKAN_ICD intel_icd.x86_64.json PATHS /usr/share/vulkan/icd.d NO_DEFAULT_PATH)
if(SPH_NO_DEVICE_VULKAN_ICD)
  sph_cli_test(profile.run_vulkan_memory_without_a_matching_device 1
    "gl_memory=vulkan: no Vulkan 1.1 device matches the OpenGL context \\(llvmpipe.*\\(Vulkan: no devices\\)"
    -- env VK_ICD_FILENAMES=${SPH_NO_DEVICE_VULKAN_ICD} ${profile_sph} run --backend opengl --particles 100 --steps 2
    --tune gl_memory=vulkan)
endif()
sph_cli_test(profile.run_tuning_not_key_value 2 "--tune 'gl_source' is not key=value"
  -- ${profile_sph} run --backend opengl --particles 100 --steps 2 --tune gl_source)
sph_cli_test(profile.run_tuning_twice 2 "--tune: key 'gl_flush' given twice"
  -- ${profile_sph} run --backend opengl --particles 100 --steps 2 --tune gl_flush=1 --tune gl_flush=2)
sph_cli_test(profile.validate_cost_unknown_value 2 "--profile: kernels not in \\{none,passes\\}"
  -- ${profile_sph} validate cost --profile kernels --out ${CMAKE_CURRENT_BINARY_DIR}/profile_cost_bad)

# The tables: the CPU reference's three phases, the grid's passes on lavapipe (a CPU clock, but a
# timer), and llvmpipe saying why it has none.
sph_cli_test(profile.run_cpu_table 0 "integrate +[0-9.]+ ms +[0-9.]+ %"
  -- ${profile_sph} run --backend cpu --particles 200 --steps 5 --profile passes)
sph_cli_test(profile.run_steps_line_says_profiled 0 "steps +5 in [0-9.]+ s \\([^,)]+, profiled\\)"
  -- ${profile_sph} run --backend cpu --particles 200 --steps 5 --profile passes)
sph_cli_test(profile.run_vulkan_grid_table 0 "grid_count +[0-9.]+ ms +[0-9.]+ %"
  -- ${profile_sph} run --backend vulkan --preset physical --particles 400 --neighbour grid --steps 5 --profile passes)
sph_cli_test(profile.run_opengl_unavailable 0 "passes    unavailable: the GL timer of llvmpipe.*does not time the device"
  -- ${profile_sph} run --backend opengl --particles 200 --steps 5 --profile passes --tune gl_source=glsl)

sph_bench_test(profile.bad_value 2 "--profile: all not in \\{none,passes\\}"
  -- ${profile_bench} --backends cpu ${profile_tiny} --profile all)
sph_bench_test(variant.unknown_key 2 "--variant: unknown key 'gl_sorce' \\(backend tuning keys: .*gl_source"
  -- ${profile_bench} --backends vulkan,opengl ${profile_tiny} --variant gl_sorce=glsl)
sph_bench_test(variant.bad_value 2 "tuning key 'gl_source' of the opengl backend: 'hlsl' is not one of spirv, glsl"
  -- ${profile_bench} --backends opengl ${profile_tiny} --variant gl_source=hlsl)
sph_bench_test(variant.no_backend_has_it 2 "--variant 'gl_source=glsl' needs tuning keys that none of this sweep's backends \\(cpu\\) has"
  -- ${profile_bench} --backends cpu ${profile_tiny} --variant gl_source=glsl)
sph_bench_test(variant.not_key_value 2 "--variant 'vk_robust': 'vk_robust' is not key=value"
  -- ${profile_bench} --backends vulkan ${profile_tiny} --variant vk_robust)
sph_bench_test(variant.empty 2 "--variant: empty"
  -- ${profile_bench} --backends vulkan ${profile_tiny} --variant=)
sph_bench_test(variant.sweep_axis 2 "--variant: workgroup_size is a sweep axis: use --wg"
  -- ${profile_bench} --backends cpu ${profile_tiny} --variant workgroup_size=64)
sph_bench_test(variant.bad_set_value 2 "viscosity"
  -- ${profile_bench} --backends cpu ${profile_tiny} --variant viscosity=-3)
# Names and counters: the variant's suffix, the CPU phases' counters.
sph_bench_test(variant.names 0 "^opengl/dam_break/brute/n:200/wg:128/mode:compute/gl_flush:1$"
  -- ${profile_bench} --backends vulkan,opengl ${profile_tiny} --variant gl_flush=1 --variant vk_barrier=global --benchmark_list_tests)
sph_bench_test(variant.names_per_api 0 "^vulkan/dam_break/brute/n:200/wg:128/mode:compute/vk_barrier:global$"
  -- ${profile_bench} --backends vulkan,opengl ${profile_tiny} --variant gl_flush=1 --variant vk_barrier=global --benchmark_list_tests)
# The kernels' SPIR-V forms (`spirv`, declared by both GPU backends; kernels/README.md "SPIR-V
# forms"): a bad value, the GLSL source path beside a form, the names, and a tiny grid sweep of
# both forms on both APIs (every entry a timing, none an error).
sph_bench_test(variant.bad_spirv_form 2 "tuning key 'spirv' of the (vulkan|opengl) backend: 'fast' is not one of glslang, optimized, specialized"
  -- ${profile_bench} --backends vulkan,opengl ${profile_tiny} --variant spirv=fast)
sph_cli_test(profile.run_bad_spirv_form 2 "tuning key 'spirv' of the vulkan backend: 'fast' is not one of glslang, optimized, specialized"
  -- ${profile_sph} run --backend vulkan --particles 100 --steps 2 --tune spirv=fast)
sph_cli_test(profile.run_spirv_form_with_glsl_source 2 "tuning spirv=optimized of the opengl backend needs gl_source=spirv \\(got gl_source=glsl\\)"
  -- ${profile_sph} run --backend opengl --particles 100 --steps 2 --tune spirv=optimized --tune gl_source=glsl)
sph_bench_test(variant.spirv_form_names 0 "^opengl/dam_break/grid/n:200/wg:128/mode:compute/spirv:specialized$"
  -- ${profile_bench} --backends vulkan,opengl ${profile_tiny} --neighbour grid --variant spirv=optimized --variant spirv=specialized --benchmark_list_tests)
sph_bench_test(variant.spirv_forms_run 0 "^opengl/dam_break_3d/grid/n:300/wg:128/mode:compute/spirv:specialized +[0-9.]+ us .*module_kib=.*stable=1 .*neighbour:grid spirv:specialized$"
  -- ${profile_bench} --backends vulkan,opengl --sweep particles --counts 300 --mode compute --batch-ms 1 --benchmark_min_time=0.01
     --preset physical --scene dam_break_3d --neighbour grid --validate --variant spirv=optimized --variant spirv=specialized)
sph_bench_test(profile.cpu_counters 0 "pass_ms/density_pressure=.*pass_ms/force=.*profiled_ms_per_step="
  -- ${profile_bench} --backends cpu ${profile_tiny} --profile passes)

# scripts/pass_report.py on a synthetic file whose medians and ratios the test computes itself.
add_test(NAME report.passes COMMAND ${SPH_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/test_pass_report.py)
