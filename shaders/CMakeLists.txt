# shaders: GLSL kernels -> one SPIR-V 1.0 module each (glslang), validated by spirv-val for
# Vulkan 1.0 AND OpenGL 4.5, embedded into sph_kernels together with the program description
# (parameter block, specialization constants, buffers and passes) both backends execute.
set(SPH_KERNELS density_pressure force integrate grid_count grid_scan grid_scan_add grid_scatter_keys grid_scatter)
file(GLOB kernel_includes CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.glsl)

set(modules)
set(spv_files)
foreach(kernel IN LISTS SPH_KERNELS)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${kernel}.comp)
  set(spv ${CMAKE_CURRENT_BINARY_DIR}/${kernel}.spv)
  add_custom_command(OUTPUT ${spv}
    COMMAND glslang::glslangValidator -V --target-env vulkan1.0 -I${CMAKE_CURRENT_SOURCE_DIR}
            -o ${spv} ${src}
    COMMAND spirv-val --target-env vulkan1.0 ${spv}
    COMMAND spirv-val --target-env opengl4.5 ${spv}
    DEPENDS ${src} ${kernel_includes}
    COMMENT "Compiling and validating ${kernel}.comp (vulkan1.0 + opengl4.5)"
    VERBATIM)
  list(APPEND modules "${kernel}=${spv}")
  list(APPEND spv_files ${spv})
endforeach()

set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_spirv.cpp)
add_custom_command(OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} "-DMODULES=${modules}" -DOUTPUT=${embedded}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_spirv.cmake
  DEPENDS ${spv_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_spirv.cmake
  COMMENT "Embedding SPIR-V modules"
  VERBATIM)

add_library(sph_kernels STATIC program.cpp ${embedded})
target_link_libraries(sph_kernels PUBLIC sph_core PRIVATE sph_warnings)
