// The GPU backends keep compiled kernels across loads (Vulkan pipelines, GL programs): a load
// whose passes an earlier load compiled reuses them. Properties: loading a configuration again
// compiles nothing and computes bitwise what it computed the first time; a configuration with
// other specialization constants compiles its own; and a run on a backend that holds another
// configuration's kernels is bitwise the same run on a fresh backend. Under the validation layer
// (StrictBackendTest), so a reused pipeline bound with the new load's layout would be reported.
#include <cstring>
#include <functional>

#include <gtest/gtest.h>

#include "backend_opengl/opengl_backend.hpp"
#include "backend_vulkan/vulkan_backend.hpp"
#include "tests/opengl_test_peer.hpp"
#include "tests/support.hpp"
#include "tests/vulkan_test_peer.hpp"

namespace sph::test {
namespace {


ParticleState run(Backend& b, const Scene& s) {
  b.load(s.config, s.initial);
  (void)b.step(20);
  return b.read_state();
}

// `make` builds a fresh backend, `kept` reads how many kernels it holds.
void expect_reuse(const std::function<std::unique_ptr<Backend>()>& make, const std::function<std::size_t(Backend&)>& kept) {
  // Deterministic grids (bitwise reproducible runs), two sets of constants: mirror walls in 2D
  // and clamped walls in 3D.
  const Scene x = scene("dam_break", Preset::physical, 600, {{"neighbor", "grid"}, {"deterministic", true}});
  const Scene y = scene("dam_break_3d", Preset::physical, 600,
                        {{"neighbor", "grid"}, {"deterministic", true}, {"wall_model", "clamp_all"}});
  const auto fresh_y = make();
  const ParticleState y_alone = run(*fresh_y, y);

  const auto b = make();
  const ParticleState x_first = run(*b, x);
  const std::size_t after_x = kept(*b);
  EXPECT_GT(after_x, 0u);
  EXPECT_TRUE(bitwise_equal(run(*b, x), x_first)) << "the same configuration again";
  EXPECT_EQ(kept(*b), after_x) << "loading it again compiled something";
  EXPECT_TRUE(bitwise_equal(run(*b, y), y_alone)) << "after another configuration's kernels";
  EXPECT_GT(kept(*b), after_x) << "other constants, other kernels";
  const std::size_t after_y = kept(*b);
  EXPECT_TRUE(bitwise_equal(run(*b, x), x_first)) << "the first configuration once more";
  EXPECT_EQ(kept(*b), after_y);
  EXPECT_GT(compare_states(x.config, x.initial, x_first).max_position_h, 1e-3) << "the fluid moved";
}

TEST_F(StrictBackendTest, VulkanLoadsReuseEarlierPipelinesAndComputeTheSame) {
  if (!backend_available("vulkan")) GTEST_SKIP() << "no Vulkan device on this machine";
  expect_reuse([] { return std::make_unique<vulkan::VulkanBackend>(strict_options()); },
               [](Backend& b) { return vulkan::VulkanBackendTestPeer(dynamic_cast<vulkan::VulkanBackend&>(b)).kept_pipelines(); });
}

TEST_F(StrictBackendTest, OpenGLLoadsReuseEarlierProgramsAndComputeTheSame) {
  if (!backend_available("opengl")) GTEST_SKIP() << "no OpenGL device on this machine";
  expect_reuse([] { return std::make_unique<OpenGLBackend>(strict_options()); },
               [](Backend& b) { return OpenGLBackendTestPeer(dynamic_cast<OpenGLBackend&>(b)).kept_programs(); });
}

}  // namespace
}  // namespace sph::test
