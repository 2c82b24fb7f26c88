// Vulkan against OpenGL on the same scene from the same SPIR-V, both APIs handed byte-identical
// modules. After one step the positions agree to 1e-5 h: one step's float rounding, whichever
// driver compiled the kernels. After 100 steps they agree to 1e-5 h or, where the drivers round
// differently (NVIDIA's Vulkan and GL compilers do; Mesa's lavapipe and llvmpipe give bitwise
// equal states), to within what the scene itself makes of a rounding difference: the divergence
// of one backend from itself when every initial coordinate is moved by one float ulp, times ten.
// (On an H100 the paper dam break's near-wall collisions amplify rounding to 1e-2 h in 100
// steps; the physical scene stays within 3e-5 h.) Whether the states are bitwise equal is
// recorded (test output and the XML property `bitwise_equal`), not asserted.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>

#include <gtest/gtest.h>

#include "kernels/kernels.hpp"
#include "tests/support.hpp"

namespace sph::test {
namespace {

struct CrossCase {
  const char* label;
  const char* scene;
  Preset preset;
  std::int64_t particles;
  const char* neighbor;
};

// Small enough for the software drivers (O(N^2) kernels on the CPU) to take seconds.
const CrossCase kCases[] = {
    {"paper_dam_break", "dam_break", Preset::paper, 1000, "brute"},
    {"physical_dam_break_tiled", "dam_break", Preset::physical, 1000, "brute_tiled"},
};

void PrintTo(const CrossCase& c, std::ostream* os) { *os << c.label; }

class CrossBackendTest : public StrictBackendTest, public ::testing::WithParamInterface<CrossCase> {};

std::vector<ModuleDigest> sorted(std::vector<ModuleDigest> d) {
  std::sort(d.begin(), d.end(), [](const auto& a, const auto& b) { return a.kernel < b.kernel; });
  return d;
}


TEST_P(CrossBackendTest, VulkanAndOpenGLAgreeAfter100Steps) {
  const CrossCase& c = GetParam();
  for (const char* name : {"vulkan", "opengl"})
    if (!backend_available(name)) GTEST_SKIP() << "no " << name << " device here";
  const Scene s = scene(c.scene, c.preset, c.particles, {{"neighbor", c.neighbor}});
  const double h = s.config->h;

  struct Run {
    ParticleState first, last;  // after 1 and after 100 steps
    std::vector<ModuleDigest> digests;
    std::string device;
  };
  auto run = [&](const std::string& name, const ParticleState& initial) {
    auto backend = BackendRegistry::instance().create(name, strict_options());
    backend->load(s.config, initial);
    Run r;
    backend->step(1);
    r.first = backend->read_state();
    backend->step(99);
    r.last = backend->read_state();
    r.digests = backend->module_digests();
    r.device = backend->device().device + " (" + backend->device().driver + ")";
    return r;
  };
  auto max_distance = [](const ParticleState& a, const ParticleState& b) {
    double m = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, glm::length(a.position[i] - b.position[i]));
    return m;
  };
  const Run vk = run("vulkan", s.initial);
  const Run gl = run("opengl", s.initial);
  ASSERT_EQ(vk.last.size(), gl.last.size());
  const double first_dx = max_distance(vk.first, gl.first);
  EXPECT_LE(first_dx, 1e-5 * h) << "after one step: max |dx| = " << first_dx / h << " h";

  const double max_dx = max_distance(vk.last, gl.last);
  const bool equal = bitwise_equal(vk.last, gl.last);
  double bound = 1e-5 * h;
  if (max_dx > bound) {
    // The scene's own sensitivity: every initial coordinate one float ulp away, on Vulkan alone.
    ParticleState nudged = s.initial;
    for (auto& x : nudged.position)
      for (int a = 0; a < s.config->dimension; ++a) {
        const float f = static_cast<float>(x[a]);
        x[a] = std::nextafter(f, f + 1.0f);
      }
    const double sensitivity = max_distance(vk.last, run("vulkan", nudged).last);
    bound = std::max(bound, 10.0 * sensitivity);
    std::cout << "[ record   ] " << c.label << ": one ulp on the initial coordinates moves Vulkan's state by "
              << sensitivity / h << " h in 100 steps\n";
  }
  EXPECT_LE(max_dx, bound) << "after 100 steps: max |dx| = " << max_dx / h << " h";
  const auto& vk_digests = vk.digests;
  const auto& gl_digests = gl.digests;
  const std::string& vk_device = vk.device;
  const std::string& gl_device = gl.device;

  ASSERT_EQ(vk_digests.size(), kernels::kKernelCount);
  EXPECT_EQ(sorted(vk_digests), sorted(gl_digests)) << "the two APIs were handed different SPIR-V";

  RecordProperty("bitwise_equal", equal ? "true" : "false");
  RecordProperty("max_dx_over_h", std::to_string(max_dx / h));
  std::cout << "[ record   ] " << c.label << ": Vulkan on " << vk_device << " vs OpenGL on " << gl_device
            << " after 100 steps: max |dx| = " << max_dx / h << " h, states bitwise "
            << (equal ? "EQUAL" : "DIFFERENT") << "\n";
}

INSTANTIATE_TEST_SUITE_P(Scenes, CrossBackendTest, ::testing::ValuesIn(kCases),
                         [](const auto& param_info) { return std::string(param_info.param.label); });

}  // namespace
}  // namespace sph::test
