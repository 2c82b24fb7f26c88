# backend_opengl: the Backend on OpenGL 4.5+ with GL_ARB_gl_spirv, running the same embedded SPIR-V
# modules as Vulkan. Headless through EGL (device platform, Mesa's surfaceless platform as a
# fallback); a GLFW window context (window/) for the viewer. Registers itself as "opengl".
add_library(sph_backend_opengl STATIC
  gl_context.cpp
  gl_debug.cpp
  gl_device.cpp
  gl_error.cpp
  gl_frames.cpp
  gl_loader.cpp
  gl_program.cpp
  gl_renderer.cpp
  gl_view.cpp
  opengl_backend.cpp)
target_link_libraries(sph_backend_opengl
  PUBLIC sph_kernels sph_draw_shaders sph_window OpenGL::EGL OpenGL::OpenGL GLEW::GLEW
  PRIVATE sph_warnings)
