# kernels/draw: the GLSL that draws the particles (one vertex and one fragment shader) -> SPIR-V 1.0
# (glslang), validated by spirv-val for Vulkan 1.0 AND OpenGL 4.5, embedded into sph_draw_shaders
# with the parameter block's C++ mirror. Both GPU backends' renderers consume these bytes.
sph_embed_spirv(embedded NAME embedded_draw_spirv NAMESPACE sph::draw::embedded
                MODULES particles_vert=particles.vert particles_frag=particles.frag)

add_library(sph_draw_shaders STATIC draw_shaders.cpp ${embedded})
target_link_libraries(sph_draw_shaders PUBLIC sph_core PRIVATE sph_warnings)
