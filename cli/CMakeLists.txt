# cli: the `sph` command, one file per subcommand (run, scenes, devices, view, render, validate)
# and the option helpers they share. Like bench/, it stands on core, the backend registry and the
# studies; no backend is named here.

# What sph render draws over a frame on the CPU (the colour bar), a library of its own so that the
# tests check its pixels; stb_easy_font (Debian's libstb-dev) supplies the glyphs.
add_library(sph_frame_overlay STATIC frame_overlay.cpp)
target_link_libraries(sph_frame_overlay PUBLIC sph_core PRIVATE sph_warnings)
target_include_directories(sph_frame_overlay SYSTEM PRIVATE ${STB_INCLUDE_DIR})

add_executable(sph main.cpp commands.cpp options.cpp simulation_options.cpp
  run_command.cpp progress.cpp scenes_command.cpp devices_command.cpp
  draw_options.cpp png.cpp render_command.cpp view_command.cpp
  validate_command.cpp)
target_link_libraries(sph PRIVATE CLI11::CLI11 sph_frame_overlay sph_all_backends sph_studies sph_omp_defaults sph_warnings)
# stb_image_write's implementation compiles in png.cpp; as a system header it is exempt from -Werror.
target_include_directories(sph SYSTEM PRIVATE ${STB_INCLUDE_DIR})
find_package(ZLIB REQUIRED)  # PNG deflate at the best level (png.cpp)
target_link_libraries(sph PRIVATE ZLIB::ZLIB)
