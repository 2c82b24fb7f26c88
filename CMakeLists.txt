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
include(shaders/spirv.cmake)  # sph_embed_spirv(): GLSL -> validated, embedded SPIR-V
add_subdirectory(shaders)
add_subdirectory(shaders/draw)  # the particle draw (issue 8): its own list, beside the kernels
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
add_subdirectory(cli)
add_subdirectory(bench)
add_subdirectory(tests)
