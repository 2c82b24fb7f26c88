# tests: one GoogleTest binary (sph-tests) whose cases run on every backend this machine offers,
# plus command-line tests (tests/cli/*.cmake). New test files are picked up by the globs.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(sph-tests main.cpp support.cpp ${test_sources})
target_link_libraries(sph-tests PRIVATE sph_all_backends sph_kernels sph_studies sph_frame_overlay glfw GTest::gtest sph_omp_defaults sph_warnings)
target_compile_definitions(sph-tests PRIVATE SPH_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

include(GoogleTest)
gtest_discover_tests(sph-tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600)

# Command-line tests: tests/cli/expect.sh runs a command and checks its exit code and output.
set(SPH_EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect.sh)
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cmake)
foreach(file IN LISTS cli_tests)
  include(${file})
endforeach()
