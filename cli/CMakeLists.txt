# cli: the `sph` command (run, scenes, devices, ...) and option parsing shared with sph-bench.
add_library(sph_cli_options STATIC options.cpp simulation_options.cpp)
target_link_libraries(sph_cli_options PUBLIC sph_core CLI11::CLI11 PRIVATE sph_warnings)

# What sph render draws over a frame on the CPU (the colour bar), a library of its own so that the
# tests check its pixels; stb_easy_font (Debian's libstb-dev) supplies the glyphs.
add_library(sph_frame_overlay STATIC frame_overlay.cpp)
target_link_libraries(sph_frame_overlay PUBLIC sph_core PRIVATE sph_warnings)
target_include_directories(sph_frame_overlay SYSTEM PRIVATE ${STB_INCLUDE_DIR})

add_executable(sph main.cpp commands.cpp run_command.cpp progress.cpp
  draw_options.cpp png.cpp render_command.cpp view_command.cpp  # view, render
  validate_command.cpp)  # validate
target_link_libraries(sph PRIVATE sph_cli_options sph_frame_overlay sph_all_backends sph_studies sph_omp_defaults sph_warnings)
# stb_image_write's implementation compiles in png.cpp; as a system header it is exempt from -Werror.
target_include_directories(sph SYSTEM PRIVATE ${STB_INCLUDE_DIR})
find_package(ZLIB REQUIRED)  # PNG deflate at the best level (png.cpp)
target_link_libraries(sph PRIVATE ZLIB::ZLIB)
