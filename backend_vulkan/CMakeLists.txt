# backend_vulkan: the Vulkan compute backend (headless; `sph view` presents through a window of
# window/), registered as "vulkan". Linked whole into
# every executable through sph_all_backends, so its static registrar runs.
add_library(sph_backend_vulkan STATIC
  check.cpp
  device.cpp
  instance.cpp
  vulkan_backend.cpp
  vulkan_renderer.cpp
  vulkan_window.cpp
  vulkan_view.cpp
  registration.cpp)
target_link_libraries(sph_backend_vulkan PUBLIC sph_kernels sph_draw_shaders Vulkan::Vulkan PRIVATE sph_window sph_warnings)
