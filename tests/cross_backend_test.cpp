// Vulkan against OpenGL on the same scene from the same SPIR-V: after 100 steps the positions
// agree to 1e-5 h, and both APIs consumed byte-identical modules. Whether the two states are
// bitwise equal is recorded (test output and the XML property `bitwise_equal`), not asserted:
// two drivers may legitimately contract or reorder float operations differently.
#include <algorithm>
#include <cstring>
#include <iostream>

#include <gtest/gtest.h>

#include "shaders/kernels.hpp"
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

bool bitwise_equal(const ParticleState& a, const ParticleState& b) {
  // The float states widened to double compare exactly when the floats were identical.
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
  };
  return same(a.position, b.position) && same(a.velocity, b.velocity) && same(a.density, b.density) &&
         same(a.pressure, b.pressure);
}

TEST_P(CrossBackendTest, VulkanAndOpenGLAgreeAfter100Steps) {
  const CrossCase& c = GetParam();
  for (const char* name : {"vulkan", "opengl"})
    if (!backend_available(name)) GTEST_SKIP() << "no " << name << " device here";
  const Scene s = scene(c.scene, c.preset, c.particles, {{"neighbor", c.neighbor}});
  const double h = s.config->h;

  auto run = [&](const std::string& name, std::vector<ModuleDigest>& digests, std::string& device) {
    auto backend = BackendRegistry::instance().create(name, strict_options());
    backend->load(s.config, s.initial);
    backend->step(100);
    digests = backend->module_digests();
    device = backend->device().device + " (" + backend->device().driver + ")";
    return backend->read_state();
  };
  std::vector<ModuleDigest> vk_digests, gl_digests;
  std::string vk_device, gl_device;
  const ParticleState vk = run("vulkan", vk_digests, vk_device);
  const ParticleState gl = run("opengl", gl_digests, gl_device);

  ASSERT_EQ(vk.size(), gl.size());
  double max_dx = 0.0;
  for (std::size_t i = 0; i < vk.size(); ++i) max_dx = std::max(max_dx, glm::length(vk.position[i] - gl.position[i]));
  EXPECT_LE(max_dx, 1e-5 * h) << "max |dx| = " << max_dx / h << " h";

  ASSERT_EQ(vk_digests.size(), kernels::kKernelCount);
  EXPECT_EQ(sorted(vk_digests), sorted(gl_digests)) << "the two APIs were handed different SPIR-V";

  const bool equal = bitwise_equal(vk, gl);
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
