# backend_opengl: the Backend on OpenGL 4.5+ with GL_ARB_gl_spirv, running the same embedded SPIR-V
# modules as Vulkan. Headless through EGL (device platform, Mesa's surfaceless platform as a
# fallback); a GLFW window context (window/) for the viewer. Registers itself as "opengl".
# The backend's own compute module (not a simulation kernel): the buffer clear of gl_clear=compute.
sph_embed_spirv(embedded_clear NAME embedded_clear_spirv NAMESPACE sph::gl::embedded
                MODULES clear_words=clear_words.comp)

add_library(sph_backend_opengl STATIC
  ${embedded_clear}
  gl_context.cpp
  gl_debug.cpp
  gl_device.cpp
  gl_error.cpp
  gl_frames.cpp
  gl_loader.cpp
  gl_program.cpp
  gl_renderer.cpp
  gl_view.cpp
  gl_vulkan_memory.cpp
  opengl_backend.cpp)
target_link_libraries(sph_backend_opengl
  PUBLIC sph_kernels sph_draw_shaders sph_window OpenGL::EGL OpenGL::OpenGL GLEW::GLEW
  PRIVATE sph_warnings)
# gl_memory=vulkan (gl_vulkan_memory.cpp): storage buffers on memory that Vulkan allocated and
# exported, imported through GL_EXT_memory_object_fd. Vulkan is found by the top-level
# CMakeLists.txt, as for backend_vulkan; nothing of backend_vulkan is used.
target_link_libraries(sph_backend_opengl PRIVATE Vulkan::Vulkan)
