cmake_minimum_required(VERSION 3.25)
project(sph-bench VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SPH_WERROR "Treat compiler warnings as errors" ON)
option(SPH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

# Every dependency comes from a Debian 12 package (scripts/setup.sh installs them).
find_package(Vulkan REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(GLEW REQUIRED)
find_package(glfw3 3.3 REQUIRED)
find_package(glslang CONFIG REQUIRED)            # glslang::glslangValidator compiles the kernels
find_package(SPIRV-Tools-tools CONFIG REQUIRED)  # spirv-val checks them for both APIs
# The optimizer library (kernels' spirv=specialized: specialization constants frozen and the
# performance passes run at load). Debian's spirv-tools ships its CMake config; elsewhere the
# static libraries and header are looked up directly.
find_package(SPIRV-Tools-opt CONFIG QUIET)
if(NOT TARGET SPIRV-Tools-opt)
  find_path(SPH_SPIRV_TOOLS_INCLUDE spirv-tools/optimizer.hpp REQUIRED)
  find_library(SPH_SPIRV_TOOLS_OPT_LIB SPIRV-Tools-opt REQUIRED)
  find_library(SPH_SPIRV_TOOLS_LIB NAMES SPIRV-Tools SPIRV-Tools-shared REQUIRED)
  add_library(SPIRV-Tools-opt INTERFACE IMPORTED)
  target_include_directories(SPIRV-Tools-opt INTERFACE ${SPH_SPIRV_TOOLS_INCLUDE})
  target_link_libraries(SPIRV-Tools-opt INTERFACE ${SPH_SPIRV_TOOLS_OPT_LIB} ${SPH_SPIRV_TOOLS_LIB})
endif()
find_package(glm CONFIG REQUIRED)
find_package(benchmark CONFIG REQUIRED)
find_package(nlohmann_json 3.10 CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(GTest REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)
find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)

# One place for the warning policy; every target of ours links it.
add_library(sph_warnings INTERFACE)
target_compile_options(sph_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual
  -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
  $<$<BOOL:${SPH_WERROR}>:-Werror>)
if(SPH_SANITIZE)
  # The asan preset compiles at -O1 -g1 (CMakePresets.json): the sanitizers' usual level, and line
  # tables are all their stack traces need; it builds in about half the time of -O2 -g.
  # GCC's -Wmaybe-uninitialized is unreliable under the sanitizers (GCC says so itself): with
  # GCC 12 it fires inside libstdc++'s std::regex/std::function at -O2, which -Werror would make
  # fatal; the release build keeps the warning.
  target_compile_options(sph_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                -fno-sanitize-recover=undefined
                                                $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  target_link_options(sph_warnings INTERFACE -fsanitize=address,undefined)
endif()


enable_testing()
add_subdirectory(core)
include(kernels/spirv.cmake)  # sph_embed_spirv(): GLSL -> validated, embedded SPIR-V
add_subdirectory(kernels)
add_subdirectory(kernels/draw)  # the particle draw: its own list, beside the kernels
add_subdirectory(window)  # the viewer's GLFW window, below the backends
add_subdirectory(backend_vulkan)
add_subdirectory(backend_opengl)

# Executables link every backend through this target. The GPU backends register themselves with
# static BackendRegistrar objects, so their archives are linked whole.
add_library(sph_all_backends INTERFACE)
target_link_libraries(sph_all_backends INTERFACE sph_core)
foreach(backend IN ITEMS sph_backend_vulkan sph_backend_opengl)
  if(TARGET ${backend})
    target_link_libraries(sph_all_backends INTERFACE "$<LINK_LIBRARY:WHOLE_ARCHIVE,${backend}>")
  endif()
endforeach()
add_subdirectory(studies)  # the validation studies (sph validate): a library on core, beside bench
add_subdirectory(cli)
add_subdirectory(bench)
add_subdirectory(tests)

# `cmake --install build-release [--prefix P]`: sph and sph-bench into P/bin, the report scripts
# into P/share/sph-bench/scripts with links on PATH (sph-report, sph-scaling-report,
# sph-validate-plots, sph-pass-report). The scripts find their helper modules through the link.
include(GNUInstallDirs)
install(TARGETS sph sph-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(sph_script_dir ${CMAKE_INSTALL_DATADIR}/sph-bench/scripts)
install(PROGRAMS scripts/report.py scripts/scaling_report.py scripts/validate_plots.py scripts/pass_report.py
        DESTINATION ${sph_script_dir})
install(FILES scripts/outputs.py scripts/needs.py DESTINATION ${sph_script_dir})
file(RELATIVE_PATH sph_script_from_bin /${CMAKE_INSTALL_BINDIR} /${sph_script_dir})
foreach(pair IN ITEMS sph-report=report.py sph-scaling-report=scaling_report.py
                      sph-validate-plots=validate_plots.py sph-pass-report=pass_report.py)
  string(REPLACE "=" ";" pair "${pair}")
  list(GET pair 0 link)
  list(GET pair 1 script)
  install(CODE "
    set(bin \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
    file(MAKE_DIRECTORY \"\${bin}\")
    message(STATUS \"Installing: \${bin}/${link} -> ${sph_script_from_bin}/${script}\")
    file(CREATE_LINK \"${sph_script_from_bin}/${script}\" \"\${bin}/${link}\" SYMBOLIC)")
endforeach()
