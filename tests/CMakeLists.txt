# tests: one GoogleTest binary (sph-tests) whose cases run on every backend this machine offers,
# plus command-line tests (tests/cli/*.cmake). New test files are picked up by the globs.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(sph-tests main.cpp support.cpp ${test_sources})
target_link_libraries(sph-tests PRIVATE sph_all_backends sph_kernels sph_studies GTest::gtest sph_omp_defaults sph_warnings)
target_compile_definitions(sph-tests PRIVATE SPH_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

include(GoogleTest)
gtest_discover_tests(sph-tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600)

# Command-line tests: tests/cli/expect.sh runs a command and checks its exit code and output.
set(SPH_EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect.sh)
# A command prefix under which the OpenGL devices lack GL_ARB_gl_spirv: Mesa's own override hides
# the extension, and glvnd is offered Mesa's EGL vendor alone (a GPU's own driver would ignore the
# override), so the backend's real check refuses every device.
find_file(SPH_MESA_EGL_VENDOR 50_mesa.json PATHS /usr/share/glvnd/egl_vendor.d /etc/glvnd/egl_vendor.d NO_DEFAULT_PATH)
set(SPH_NO_GL_SPIRV env MESA_EXTENSION_OVERRIDE=-GL_ARB_gl_spirv)
if(SPH_MESA_EGL_VENDOR)
  list(APPEND SPH_NO_GL_SPIRV __EGL_VENDOR_LIBRARY_FILENAMES=${SPH_MESA_EGL_VENDOR})
endif()
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cmake)
foreach(file IN LISTS cli_tests)
  include(${file})
endforeach()
