# Command-line behaviour of the opengl backend (llvmpipe in CI).
sph_cli_test(opengl_run 0 "\\((wall_clock_fallback|gpu_timestamps)\\): [0-9.]+ steps/s"
  -- $<TARGET_FILE:sph> run --backend opengl --preset paper --scene dam_break --particles 500 --steps 20)
sph_cli_test(opengl_run_validate 0 "checks .* stable"
  -- $<TARGET_FILE:sph> run --backend opengl --validate --preset physical --scene dam_break --particles 300
     --steps 10 --neighbour brute_tiled)
# The headless path never opens an X connection: a display that does not exist changes nothing.
sph_cli_test(opengl_headless_ignores_display 0 "steps/s"
  -- env DISPLAY=:4321 WAYLAND_DISPLAY=none $<TARGET_FILE:sph> run --backend opengl --particles 200 --steps 5)
sph_cli_test(opengl_without_gl_spirv 1 "lacks GL_ARB_gl_spirv"
  -- ${SPH_NO_GL_SPIRV} $<TARGET_FILE:sph> run --backend opengl --particles 200 --steps 5)
sph_cli_test(opengl_without_gl_spirv_listed 0 "opengl +\\[0\\] .*\\[no GL_ARB_gl_spirv: unusable\\]"
  -- ${SPH_NO_GL_SPIRV} $<TARGET_FILE:sph> devices)
sph_cli_test(opengl_workgroup_over_limit 1 "work-group size 2048 exceeds this device's limit"
  -- $<TARGET_FILE:sph> run --backend opengl --particles 200 --steps 5 --wg 2048)
sph_cli_test(opengl_device_by_index 0 "steps/s"
  -- $<TARGET_FILE:sph> run --backend opengl --device 0 --particles 200 --steps 5)
sph_cli_test(opengl_unknown_device 2 "no OpenGL device matches --device 'no-such-gpu'"
  -- $<TARGET_FILE:sph> run --backend opengl --device no-such-gpu --particles 200 --steps 5)
sph_cli_test(opengl_devices_listed 0 "opengl +\\[0\\] .*\\| opengl 4\\.[5-9]"
  -- $<TARGET_FILE:sph> devices)

# The GLFW window context needs a display: under Xvfb the window test runs (a skip fails here).
find_program(SPH_XVFB_RUN xvfb-run)
if(SPH_XVFB_RUN)
  sph_cli_test(opengl_glfw_window_under_xvfb 0 "\\[  PASSED  \\] 1 test"
    -- ${SPH_XVFB_RUN} -a $<TARGET_FILE:sph-tests> --gtest_filter=OpenGLBackendTest.RunsInAGlfwWindowContext)
endif()
