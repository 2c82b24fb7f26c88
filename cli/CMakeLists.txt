# cli: the `sph` command (run, scenes, devices, ...) and option parsing shared with sph-bench.
add_library(sph_cli_options STATIC options.cpp simulation_options.cpp)
target_link_libraries(sph_cli_options PUBLIC sph_core CLI11::CLI11 PRIVATE sph_warnings)

add_executable(sph main.cpp commands.cpp run_command.cpp)
target_link_libraries(sph PRIVATE sph_cli_options sph_all_backends sph_warnings)
