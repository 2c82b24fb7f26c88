// A step that never completes: the wait for its fence gives up with a clear error instead
// of hanging the run, on both GPU-API backends. A test peer's hook makes the next batch one that never
// completes (Vulkan: its fence is reset and never submitted, so vkWaitForFences really times out;
// OpenGL: the waits see no fence or milestone signalled) with a short timeout instead of a minute.
#include <chrono>
#include <string>

#include <gtest/gtest.h>

#include "backend_opengl/opengl_backend.hpp"
#include "backend_vulkan/vulkan_backend.hpp"
#include "core/error.hpp"
#include "tests/opengl_test_peer.hpp"
#include "tests/support.hpp"
#include "tests/vulkan_test_peer.hpp"

namespace sph::test {
namespace {

// The Error a call throws; empty if it returns or throws anything else.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return {};
}

class HardeningTimeout : public StrictBackendTest {};

TEST_F(HardeningTimeout, AVulkanBatchThatNeverCompletesTimesOutWithAClearError) {
  if (!backend_available("vulkan")) GTEST_SKIP() << "no Vulkan device on this machine";
  vulkan::VulkanBackend backend(strict_options());
  const Scene s = scene("dam_break", Preset::paper, 500);
  backend.load(s.config, s.initial);
  (void)backend.step(2);  // healthy before
  vulkan::VulkanBackendTestPeer(backend).hang_next_batch(0.2);
  const auto start = std::chrono::steady_clock::now();
  const std::string message = error_of([&] { (void)backend.step(2); });
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(message.find("did not finish within 0.2 s (vkWaitForFences returned VK_TIMEOUT)"), std::string::npos)
      << message;
  EXPECT_NE(message.find("looks hung"), std::string::npos) << message;
  EXPECT_GE(waited, 0.19) << "it waited for the timeout";
  EXPECT_LT(waited, 10.0) << "and not much longer";
  // A backend whose device looked hung refuses further work rather than waiting again.
  const std::string after = error_of([&] { (void)backend.step(1); });
  EXPECT_NE(after.find("lost or hung"), std::string::npos) << after;
}

TEST_F(HardeningTimeout, AnOpenGLBatchThatNeverCompletesTimesOutWithAClearError) {
  if (!backend_available("opengl")) GTEST_SKIP() << "no OpenGL device on this machine";
  OpenGLBackend backend(strict_options());
  const Scene s = scene("dam_break", Preset::paper, 500);
  backend.load(s.config, s.initial);
  (void)backend.step(2);
  OpenGLBackendTestPeer(backend).hang_next_batch(std::chrono::milliseconds(200));
  const auto start = std::chrono::steady_clock::now();
  // 16 steps: milestones between them, none of which is seen to complete.
  const std::string message = error_of([&] { (void)backend.step(16); });
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(message.find("a batch of 16 steps on "), std::string::npos) << message;
  EXPECT_NE(message.find("made no progress for 0.2 s"), std::string::npos) << message;
  EXPECT_NE(message.find("glClientWaitSync timed out): the device appears hung"), std::string::npos) << message;
  EXPECT_GE(waited, 0.19);
  EXPECT_LT(waited, 10.0);
  // The hook is one batch only: the next one completes normally.
  EXPECT_EQ(backend.step(2).steps, 2);
}

}  // namespace
}  // namespace sph::test
