# shaders/draw: the GLSL that draws the particles (one vertex and one fragment shader) -> SPIR-V 1.0
# (glslang), validated by spirv-val for Vulkan 1.0 AND OpenGL 4.5, embedded into sph_draw_shaders
# with the parameter block's C++ mirror. Both GPU backends' renderers consume these bytes.
set(SPH_DRAW_SHADERS particles.vert particles.frag)

set(modules)
set(spv_files)
foreach(shader IN LISTS SPH_DRAW_SHADERS)
  string(REPLACE "." "_" symbol ${shader})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${shader})
  set(spv ${CMAKE_CURRENT_BINARY_DIR}/${symbol}.spv)
  add_custom_command(OUTPUT ${spv}
    COMMAND glslang::glslangValidator -V --target-env vulkan1.0 -o ${spv} ${src}
    COMMAND spirv-val --target-env vulkan1.0 ${spv}
    COMMAND spirv-val --target-env opengl4.5 ${spv}
    DEPENDS ${src}
    COMMENT "Compiling and validating draw shader ${shader} (vulkan1.0 + opengl4.5)"
    VERBATIM)
  list(APPEND modules "${symbol}=${spv}")
  list(APPEND spv_files ${spv})
endforeach()

set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_draw_spirv.cpp)
add_custom_command(OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} "-DMODULES=${modules}" -DOUTPUT=${embedded}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_draw_spirv.cmake
  DEPENDS ${spv_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_draw_spirv.cmake
  COMMENT "Embedding the draw shaders' SPIR-V"
  VERBATIM)

add_library(sph_draw_shaders STATIC draw_shaders.cpp ${embedded})
target_link_libraries(sph_draw_shaders PUBLIC sph_core PRIVATE sph_warnings)
