# core: backend-neutral model, scenes, presets, the CPU reference, metrics, results I/O.
set(SPH_BUILD_TYPE "${CMAKE_BUILD_TYPE}")
if(SPH_SANITIZE)
  set(SPH_BUILD_TYPE "${CMAKE_BUILD_TYPE}+asan+ubsan")
endif()
set(build_info ${CMAKE_CURRENT_BINARY_DIR}/generated/core/build_info.hpp)
add_custom_target(sph_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DSPH_BUILD_TYPE=${SPH_BUILD_TYPE} -DSPH_VERSION=${PROJECT_VERSION}
          -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/build_info.hpp.in -DOUTPUT=${build_info}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/git_info.cmake
  BYPRODUCTS ${build_info}
  COMMENT "Recording the git commit")

add_library(sph_core STATIC
  backend.cpp
  boundary_particles.cpp
  cell_list.cpp
  io.cpp
  json_input.cpp
  metrics.cpp
  overrides.cpp
  parse.cpp
  presets.cpp
  profiled_backend.cpp
  reference_solver.cpp
  run_support.cpp
  scene.cpp
  stepping.cpp
  sim_config.cpp
  view.cpp)
add_dependencies(sph_core sph_build_info)
target_include_directories(sph_core PUBLIC ${PROJECT_SOURCE_DIR}
                                    PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(sph_core PUBLIC glm::glm nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX
                               PRIVATE sph_warnings)
# Linked into each executable (sph, sph-bench, sph-tests): a passive OpenMP wait policy unless
# OMP_WAIT_POLICY is set (omp_defaults.cpp says why it must be an executable's object).
add_library(sph_omp_defaults OBJECT omp_defaults.cpp)
target_link_libraries(sph_omp_defaults PRIVATE sph_warnings)
