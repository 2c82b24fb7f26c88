# window: the viewer's GLFW window (`sph view`), the one part that touches GLFW. Beside core and
# below the backends: each GPU backend's BackendFactory::open_view opens one and draws into it;
# the viewer drives it through core's ViewWindow.
add_library(sph_window STATIC window.cpp)
target_link_libraries(sph_window PUBLIC sph_core Vulkan::Headers PRIVATE glfw sph_warnings)  # Vulkan: vulkan_surface.hpp
