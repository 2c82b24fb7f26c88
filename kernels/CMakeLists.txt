# kernels: GLSL kernels -> one SPIR-V 1.0 module each (glslang), validated by spirv-val for
# Vulkan 1.0 AND OpenGL 4.5, embedded into sph_kernels together with the program description
# (parameter block, specialization constants, buffers and passes) both backends execute. Each
# module is embedded twice: as glslang wrote it and after `spirv-opt -O` (the `spirv` tuning's
# forms, spirv_forms.cpp; the third form is made at load with the optimizer library).
set(SPH_KERNELS density_pressure force integrate grid_count grid_scan grid_scan_add grid_scatter_keys grid_scatter
    density_gradient density_continuity)
file(GLOB kernel_includes CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.glsl)

set(kernel_modules)
foreach(kernel IN LISTS SPH_KERNELS)
  list(APPEND kernel_modules "${kernel}=${kernel}.comp")
endforeach()
sph_embed_spirv(embedded NAME embedded_spirv NAMESPACE sph::kernels::embedded
                MODULES ${kernel_modules} OPTIMIZED DEPENDS ${kernel_includes})

# The same sources as GLSL text (common.glsl pasted in), for the OpenGL backend's diagnostic that
# lets the GL driver compile them itself.
set(glsl_modules)
set(glsl_files)
foreach(kernel IN LISTS SPH_KERNELS)
  list(APPEND glsl_modules "${kernel}=${CMAKE_CURRENT_SOURCE_DIR}/${kernel}.comp")
  list(APPEND glsl_files ${CMAKE_CURRENT_SOURCE_DIR}/${kernel}.comp)
endforeach()
set(embedded_glsl ${CMAKE_CURRENT_BINARY_DIR}/embedded_glsl.cpp)
add_custom_command(OUTPUT ${embedded_glsl}
  COMMAND ${CMAKE_COMMAND} "-DMODULES=${glsl_modules}" -DOUTPUT=${embedded_glsl}
          -DNAMESPACE=sph::kernels::embedded -DCOMMON=${CMAKE_CURRENT_SOURCE_DIR}/common.glsl
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_glsl.cmake
  DEPENDS ${glsl_files} ${kernel_includes} ${CMAKE_CURRENT_SOURCE_DIR}/embed_glsl.cmake
  COMMENT "Embedding the kernels' GLSL sources"
  VERBATIM)

add_library(sph_kernels STATIC program.cpp spirv_forms.cpp ${embedded} ${embedded_glsl})
target_link_libraries(sph_kernels PUBLIC sph_core PRIVATE sph_warnings SPIRV-Tools-opt)
