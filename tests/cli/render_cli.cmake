# Command-line behaviour of `sph render` (headless PNG frames) and `sph view` (a window, run under
# Xvfb) on both GPU backends (lavapipe / llvmpipe in CI), Vulkan validation and KHR_debug on:
# with --validate either command exits 1 when any message was reported.
set(render_out ${CMAKE_CURRENT_BINARY_DIR}/render_cli)
file(MAKE_DIRECTORY ${render_out})
set(SPH_CHECK_FRAMES ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_frames.sh)
set(sph_exe $<TARGET_FILE:sph>)
set(SPH_EXPECT_ALL ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_csv.sh)  # exit 0 and every --expect (no CSV)

# Frames at steps 0, 10 and 20, the paper's look, on each API; the opengl one with a DISPLAY that
# points nowhere (the headless path never opens X).
add_test(NAME cli.render_vulkan_paper_frames COMMAND ${SPH_CHECK_FRAMES}
  --dir ${render_out}/vulkan --count 3 --size 1000x1000
  --expect "frames +1000 x 1000, uniform colour, points 5 px, ortho camera, box outlined, every"
  --expect "frame +step 20 .*vk_step_000020\\.png" --expect "done +3 frames; 20 steps"
  -- ${sph_exe} render --backend vulkan --validate --scene cube_drop --particles 500 --steps 20 --every 10
     --frames ${render_out}/vulkan --prefix vk_)
add_test(NAME cli.render_opengl_headless_ignores_display COMMAND ${SPH_CHECK_FRAMES}
  --dir ${render_out}/opengl --count 3 --size 1000x1000
  --expect "frames +1000 x 1000, speed over \\[0, [0-9.]+\\], points 5 px, ortho camera, every"
  -- env DISPLAY=:4321 WAYLAND_DISPLAY=none ${sph_exe} render --backend opengl --validate --scene dam_break
     --particles 500 --steps 20 --every 10 --frames ${render_out}/opengl --color speed --outline off --color-bar off)
# 3D: an orbit view coloured by pressure (its default range stated), round points, another size;
# steps that are not a multiple of --every end with a frame at the last step.
add_test(NAME cli.render_3d_orbit_coloured COMMAND ${SPH_CHECK_FRAMES}
  --dir ${render_out}/orbit --count 3 --size 320x240
  --expect "frames +320 x 240, pressure over \\[[-0-9.e+]+, [-0-9.e+]+\\], points 4 px \\(round\\), orbit camera, box outlined, colour bar,"
  --expect "frame +step 7 "
  -- ${sph_exe} render --backend vulkan --validate --scene dam_break_3d --preset physical --particles 400
     --steps 7 --every 5 --color pressure --round --point-size 4 --size 320x240 --frames ${render_out}/orbit)

# --video: ffmpeg is looked up on PATH before anything runs; without it a one-line error and no
# frame written.
sph_cli_test(render_video_without_ffmpeg 1 "--video .* needs ffmpeg, which is not on PATH"
  --no-file ${render_out}/noffmpeg/step_000000.png
  -- env PATH=/nonexistent ${sph_exe} render --backend vulkan --particles 200 --steps 2 --every 1
     --frames ${render_out}/noffmpeg --video ${render_out}/noffmpeg.mp4)
find_program(SPH_FFMPEG ffmpeg)
if(SPH_FFMPEG)
  sph_cli_test(render_video_with_ffmpeg 0 "video +.*render_cli/video\\.mp4 \\(3 frames"
    -- ${sph_exe} render --backend opengl --particles 300 --steps 4 --every 2 --size 200x150
       --frames ${render_out}/video --video ${render_out}/video.mp4)
endif()

# Bad input: exit code 2, one line on stderr.
sph_cli_test(render_every_zero 2 "--every must be positive"
  -- ${sph_exe} render --particles 200 --steps 2 --every 0 --frames ${render_out}/bad)
sph_cli_test(render_unknown_field 2 "unknown colour field 'velocity' \\(known: none, speed, density, pressure\\)"
  -- ${sph_exe} render --particles 200 --steps 2 --color velocity --frames ${render_out}/bad)
sph_cli_test(render_bad_size 2 "--size takes WIDTHxHEIGHT"
  -- ${sph_exe} render --particles 200 --steps 2 --size 1000 --frames ${render_out}/bad)
sph_cli_test(render_empty_range 2 "--range needs two different values"
  -- ${sph_exe} render --particles 200 --steps 2 --color speed --range 3:3 --frames ${render_out}/bad)
sph_cli_test(render_cpu_cannot_draw 2 "the cpu backend cannot draw"
  -- ${sph_exe} render --backend cpu --particles 200 --steps 2 --frames ${render_out}/bad)
sph_cli_test(render_needs_a_directory 2 "--frames is required"
  -- ${sph_exe} render --particles 200 --steps 2)
sph_cli_test(view_cpu_cannot_draw 2 "sph view draws with a GPU API"
  -- ${sph_exe} view --backend cpu --particles 200 --frames 1)
# Without a display the viewer says what it needs (and render does not).
sph_cli_test(view_without_display 1 "needs a display"
  -- env -u DISPLAY -u WAYLAND_DISPLAY ${sph_exe} view --backend vulkan --particles 200 --frames 1)

# The viewer: 60 frames (one step each) under Xvfb on each API, vsync off, validation clean.
find_program(SPH_XVFB_RUN xvfb-run)
if(SPH_XVFB_RUN)
  sph_cli_test(view_vulkan_60_frames_under_xvfb 0
    "viewer +60 frames, 60 steps in .*present mode (IMMEDIATE|MAILBOX)"
    -- ${SPH_XVFB_RUN} -a ${sph_exe} view --backend vulkan --validate --scene dam_break --particles 500 --frames 60)
  sph_cli_test(view_opengl_60_frames_under_xvfb 0 "viewer +60 frames, 60 steps in .*swap interval 0"
    -- ${SPH_XVFB_RUN} -a ${sph_exe} view --backend opengl --validate --scene dam_break --particles 500 --frames 60)
  add_test(NAME cli.view_vulkan_3d_orbit_under_xvfb COMMAND ${SPH_EXPECT_ALL}
    --expect "colour +speed over \\[0, [0-9.]+\\]" --expect "viewer +60 frames, 120 steps"
    -- ${SPH_XVFB_RUN} -a ${sph_exe} view --backend vulkan --validate --scene dam_break_3d --preset physical
       --particles 400 --frames 60 --steps-per-frame 2 --color speed --round --size 400x300)
  # What the window shows is the expected frame (the swapchain image / the back buffer read back).
  sph_cli_test(view_window_pixels_under_xvfb 0 "\\[  PASSED  \\] 2 tests"
    -- ${SPH_XVFB_RUN} -a $<TARGET_FILE:sph-tests> --gtest_filter=RenderWindowTest.*)
  sph_cli_test(view_opengl_paused_draws_without_stepping 0 "viewer +60 frames, 0 steps"
    -- ${SPH_XVFB_RUN} -a ${sph_exe} view --backend opengl --validate --particles 300 --frames 60 --paused)
else()
  add_test(NAME cli.view_under_xvfb_skipped COMMAND ${CMAKE_COMMAND} -E echo
    "xvfb-run is not installed (scripts/setup.sh installs xvfb): the viewer tests under Xvfb are skipped")
  set_tests_properties(cli.view_under_xvfb_skipped PROPERTIES SKIP_REGULAR_EXPRESSION "are skipped")
endif()
