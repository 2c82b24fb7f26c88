# shaders: GLSL kernels -> one SPIR-V 1.0 module each (glslang), validated by spirv-val for
# Vulkan 1.0 AND OpenGL 4.5, embedded into sph_kernels together with the program description
# (parameter block, specialization constants, buffers and passes) both backends execute.
set(SPH_KERNELS density_pressure force integrate grid_count grid_scan grid_scan_add grid_scatter_keys grid_scatter
    density_gradient density_continuity)
file(GLOB kernel_includes CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.glsl)

set(kernel_modules)
foreach(kernel IN LISTS SPH_KERNELS)
  list(APPEND kernel_modules "${kernel}=${kernel}.comp")
endforeach()
sph_embed_spirv(embedded NAME embedded_spirv NAMESPACE sph::kernels::embedded
                MODULES ${kernel_modules} DEPENDS ${kernel_includes})

add_library(sph_kernels STATIC program.cpp ${embedded})
target_link_libraries(sph_kernels PUBLIC sph_core PRIVATE sph_warnings)
