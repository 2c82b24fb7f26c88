// What the viewer shows: the frame presented to a GLFW window (Vulkan: the swapchain image after
// the blit, copied before presentation; OpenGL: the back buffer before the swap) is the frame
// the CPU rasteriser expects, the right way up, in the right colours. Needs a display: without
// one the tests skip; tests/cli/render_cli.cmake runs them under Xvfb where xvfb-run exists.
#include <vulkan/vulkan.h>

#include "backend_opengl/gl.hpp"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "backend_opengl/gl_context.hpp"
#include "backend_opengl/opengl_backend.hpp"
#include "backend_vulkan/vulkan_backend.hpp"
#include "core/error.hpp"
#include "tests/opengl_test_peer.hpp"
#include "tests/render_support.hpp"
#include "tests/vulkan_test_peer.hpp"

namespace sph::test {
namespace {

constexpr std::uint32_t kWidth = 80, kHeight = 60;

DrawSettings window_settings() {
  DrawSettings s;
  s.width = kWidth;
  s.height = kHeight;
  const float bg[4] = {0.1f, 0.3f, 0.6f, 1.0f}, fg[4] = {0.9f, 0.5f, 0.2f, 1.0f};
  std::copy(bg, bg + 4, s.background);
  std::copy(fg, fg + 4, s.color);
  return s;
}

// Particles on pixel centres near three corners and in the middle: a flipped or channel-swapped
// window cannot match.
Scene window_state() {
  return state_with({pixel_centre(6, 5, kWidth, kHeight), pixel_centre(72, 6, kWidth, kHeight),
                     pixel_centre(8, 52, kWidth, kHeight), pixel_centre(40, 30, kWidth, kHeight)});
}

void expect_window_shows(const Image& got, const DrawSettings& s, const Scene& sc, const std::string& what) {
  ASSERT_EQ(got.width, s.width) << what;
  ASSERT_EQ(got.height, s.height) << what;
  const ReferenceImage want = reference_points(s, sc.initial, std::vector<Rgba>(sc.initial.size(), rgba(s.color)));
  const ImageDifference d = difference(got, want.image, 1, &want.ambiguous);
  EXPECT_EQ(d.pixels, 0u) << what << ": " << d.pixels << " pixels differ, first at (" << d.first_x << ", "
                          << d.first_y << "): got " << describe(pixel(got, d.first_x, d.first_y)) << ", expected "
                          << describe(pixel(want.image, d.first_x, d.first_y));
  EXPECT_LE(channel_distance(pixel(got, 6, 5), rgba(s.color)), 1) << what << ": the top-left particle";
}

class RenderWindowTest : public StrictBackendTest {
 protected:
  void SetUp() override {
    if (std::getenv("DISPLAY") == nullptr) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  }
};

TEST_F(RenderWindowTest, VulkanSwapchainShowsTheExpectedFrame) {
  if (!backend_available("vulkan")) GTEST_SKIP() << "no Vulkan device";
  ASSERT_TRUE(glfwInit());
  ASSERT_TRUE(glfwVulkanSupported());
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(kWidth, kHeight, "sph render test", nullptr, nullptr);
  ASSERT_NE(window, nullptr);
  {
    vulkan::WindowSurface surface;
    std::uint32_t count = 0;
    const char** names = glfwGetRequiredInstanceExtensions(&count);
    for (std::uint32_t i = 0; i < count; ++i) surface.instance_extensions.emplace_back(names[i]);
    surface.create_surface = [window](VkInstance instance) {
      VkSurfaceKHR s = VK_NULL_HANDLE;
      if (glfwCreateWindowSurface(instance, window, nullptr, &s) != VK_SUCCESS) throw Error("no surface");
      return s;
    };
    surface.framebuffer_size = [window] {
      int w = 0, h = 0;
      glfwGetFramebufferSize(window, &w, &h);
      return VkExtent2D{static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h)};
    };
    vulkan::VulkanBackend backend(strict_options(), std::move(surface));
    const Scene sc = window_state();
    backend.load(sc.config, sc.initial);
    const DrawSettings s = window_settings();
    for (int frame = 0; frame < 3; ++frame) {  // a few frames in flight before the checked one
      glfwPollEvents();
      backend.present(0, s);
    }
    const std::string mode = backend.present_mode();
    EXPECT_TRUE(mode == "IMMEDIATE" || mode == "MAILBOX") << "vsync is off by default, got " << mode;
    vulkan::VulkanBackendTestPeer(backend).capture_next_present();
    backend.present(0, s);
    try {
      expect_window_shows(vulkan::VulkanBackendTestPeer(backend).presented_image(), s, sc, "vulkan swapchain");
    } catch (const Unsupported& e) {
      ADD_FAILURE() << e.what();
    }
    // Drawing into the window leaves the simulation alone; stepping in it moves the particles.
    backend.present(5, s);
    EXPECT_NE(backend.read_state().position[3], sc.initial.position[3]);
  }
  glfwDestroyWindow(window);
  glfwTerminate();
}

TEST_F(RenderWindowTest, OpenGLWindowShowsTheExpectedFrame) {
  if (!backend_available("opengl")) GTEST_SKIP() << "no OpenGL device";
  gl::WindowSettings w;
  w.width = kWidth;
  w.height = kHeight;
  w.debug = true;
  auto context = std::make_unique<gl::GlfwContext>(w);
  GLFWwindow* window = context->window().handle();
  OpenGLBackend backend(std::move(context), strict_options());
  const Scene sc = window_state();
  backend.load(sc.config, sc.initial);
  const DrawSettings s = window_settings();
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window, &fw, &fh);
  ASSERT_EQ(fw, static_cast<int>(kWidth));
  ASSERT_EQ(fh, static_cast<int>(kHeight));
  backend.draw_to_window(0, s, kWidth, kHeight);
  expect_window_shows(OpenGLBackendTestPeer(backend).window_image(kWidth, kHeight), s, sc, "opengl window");
  glfwSwapBuffers(window);
  backend.draw_to_window(5, s, kWidth, kHeight);
  glfwSwapBuffers(window);
  EXPECT_NE(backend.read_state().position[3], sc.initial.position[3]);
}

}  // namespace
}  // namespace sph::test
