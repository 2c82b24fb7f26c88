// Frame mode (one step + one draw per frame, the paper's loop) on each GPU backend, and the two
// APIs against each other: frames advance the simulation exactly as steps do, the frame drawn is
// the state stepped to (the CPU rasteriser of the read-back state agrees), Vulkan and OpenGL give
// the same image of the same state, and synchronization validation reports a draw recorded
// without its barriers (so the clean runs are clean because the barriers are right).
#include <cmath>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "backend_vulkan/vulkan_backend.hpp"
#include "tests/vulkan_test_peer.hpp"
#include "core/error.hpp"
#include "core/view.hpp"
#include "tests/render_support.hpp"

namespace sph::test {
namespace {

// The paper dam break at a small N with every particle nudged off the lattice by a fixed
// pseudo-random fraction of the spacing: lattice positions fall exactly on pixel corners of the
// paper's 1000 x 1000 frame, where whether a point covers a pixel whose centre lies on its edge is
// the rasteriser's tie rule, not the particle's position.
Scene jittered_dam_break(std::int64_t n) {
  Scene s = scene("dam_break", Preset::paper, n);
  std::uint32_t seed = 12345u;
  auto next = [&] {
    seed = seed * 1664525u + 1013904223u;
    return static_cast<double>(seed >> 8) / static_cast<double>(1u << 24) - 0.5;  // [-0.5, 0.5)
  };
  for (auto& p : s.initial.position) {
    p.x += 0.3 * s.spacing * next();
    p.y += 0.3 * s.spacing * next();
    p.x = std::clamp(p.x, s.config->box.min.x, s.config->box.max.x);
    p.y = std::clamp(p.y, s.config->box.min.y, s.config->box.max.y);
  }
  return s;
}

bool bitwise_equal(const ParticleState& a, const ParticleState& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a.position[i], &b.position[i], sizeof(glm::dvec3)) != 0 ||
        std::memcmp(&a.velocity[i], &b.velocity[i], sizeof(glm::dvec3)) != 0)
      return false;
  return true;
}

class RenderFramesTest : public StrictBackendTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(RenderFramesTest, FramesStepExactlyAsStepsDoAndDrawTheStateSteppedTo) {
  auto framed = make_backend_or_skip(GetParam());
  if (!framed) GTEST_SKIP() << GetParam() << " has no device here";
  auto stepped = make_backend_or_skip(GetParam());
  const Scene s = jittered_dam_break(1500);
  framed->load(s.config, s.initial);
  stepped->load(s.config, s.initial);

  EXPECT_EQ(framed->frames(0, DrawSettings{}).steps, 0);
  const DrawSettings paper;  // the paper's look: 1000 x 1000, black 5-pixel points on 0.92 grey
  const BatchTiming t = framed->frames(4, paper);
  stepped->step(4);
  EXPECT_EQ(t.steps, 4);
  EXPECT_GT(t.device_seconds, 0.0);
  EXPECT_GT(t.wall_seconds, 0.0);
  EXPECT_GE(t.cpu_seconds, 0.0);
  EXPECT_NE(t.source, TimingSource::cpu);
  const ParticleState state = framed->read_state();
  EXPECT_TRUE(bitwise_equal(state, stepped->read_state())) << "drawing changed the simulation";

  const Image image = framed->read_image();
  ASSERT_EQ(image.width, 1000u);
  ASSERT_EQ(image.height, 1000u);
  EXPECT_EQ(pixel(image, 999, 0).r, unorm8(0.92f)) << "the top right corner is empty in a dam break";
  // The particles drawn are the particles stepped to: every pixel as the CPU rasteriser of the
  // read-back state says, but those whose centres lie within 1/64 pixel of a point's edge.
  const ReferenceImage want = reference_points(paper, state, std::vector<Rgba>(state.size(), rgba(paper.color)));
  const ImageDifference d = difference(image, want.image, 1, &want.ambiguous);
  const std::size_t covered = covered_pixels(want.image, rgba(paper.background));
  EXPECT_GT(covered, 1500u * 20u);
  // Particles resting on a wall sit exactly on the edge of the view, whose points may or may not
  // be clipped: all their pixels are ambiguous, a few dozen particles' worth here.
  EXPECT_LE(want.ambiguous_count(), covered / 10);
  EXPECT_EQ(d.pixels, 0u) << d.pixels << " of " << covered << " pixels differ, first at (" << d.first_x << ", "
                          << d.first_y << ")";

  // A batch of another size and another frame size: new commands, the same simulation.
  DrawSettings small = paper;
  small.width = 320;
  small.height = 200;
  framed->frames(3, small);
  stepped->step(3);
  EXPECT_TRUE(bitwise_equal(framed->read_state(), stepped->read_state()));
  const Image small_image = framed->read_image();
  EXPECT_EQ(small_image.width, 320u);
  EXPECT_EQ(small_image.height, 200u);
  // A step after frames, frames after a step: the barriers between the two kinds of work hold
  // (validation would report a hazard) and the results stay identical.
  framed->step(2);
  stepped->frames(2, small);
  EXPECT_TRUE(bitwise_equal(framed->read_state(), stepped->read_state()));
}

TEST_P(RenderFramesTest, ALoadAfterFramesDrawsTheNewState) {
  auto backend = make_backend_or_skip(GetParam());
  if (!backend) GTEST_SKIP() << GetParam() << " has no device here";
  DrawSettings s;
  s.width = s.height = 64;
  const Scene a = jittered_dam_break(300);
  backend->load(a.config, a.initial);
  backend->frames(2, s);
  const Image first = backend->read_image();
  // Another configuration with other buffers: the recorded frame must not draw the old ones.
  const Scene b = state_with({pixel_centre(31, 31, 64, 64)});
  backend->load(b.config, b.initial);
  backend->draw(s);
  const Image second = backend->read_image();
  EXPECT_EQ(covered_pixels(second, rgba(s.background)), 25u);
  EXPECT_GT(covered_pixels(first, rgba(s.background)), 25u);
  backend->frames(1, s);  // steps the single particle (it falls a fraction of a pixel)
  EXPECT_GE(covered_pixels(backend->read_image(), rgba(s.background)), 20u);
}

INSTANTIATE_TEST_SUITE_P(Api, RenderFramesTest, ::testing::ValuesIn(api_backends()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

// Vulkan and OpenGL, the same state, the same settings: the same image (a pixel may differ where
// a point's edge falls within float rounding of a pixel centre).
class RenderCrossApiTest : public StrictBackendTest {
 protected:
  void SetUp() override {
    vulkan_ = make_backend_or_skip("vulkan");
    opengl_ = make_backend_or_skip("opengl");
    if (!vulkan_ || !opengl_) GTEST_SKIP() << "needs both Vulkan and OpenGL devices";
  }
  void compare(const Scene& s, const DrawSettings& settings, int frames, const std::string& what) {
    vulkan_->load(s.config, s.initial);
    opengl_->load(s.config, s.initial);
    if (frames == 0) {
      vulkan_->draw(settings);
      opengl_->draw(settings);
    } else {
      vulkan_->frames(frames, settings);
      opengl_->frames(frames, settings);
    }
    const Image v = vulkan_->read_image(), g = opengl_->read_image();
    ASSERT_EQ(v.width, g.width);
    ASSERT_EQ(v.height, g.height);
    const ImageDifference all = difference(v, g, 2);
    const std::size_t covered = covered_pixels(v, rgba(settings.background));
    EXPECT_GT(covered, 1000u) << what << ": nearly nothing drawn";
    // Where a point's edge falls within 1/64 pixel of a pixel centre the two rasterisers may
    // disagree (sub-pixel snapping, tie rules); nowhere else. 3D states overlap in depth, where
    // the reference cannot say which of two equally near points wins: there the bound is a
    // count of pixels.
    std::size_t ambiguous = 0;
    if (settings.field == ColorField::none) {
      const ParticleState state = vulkan_->read_state();
      const ReferenceImage ref = reference_points(settings, state, std::vector<Rgba>(state.size(), rgba(settings.color)));
      ambiguous = ref.ambiguous_count();
      const ImageDifference d = difference(v, g, 2, &ref.ambiguous);
      EXPECT_EQ(d.pixels, 0u) << what << ": first difference at (" << d.first_x << ", " << d.first_y << "): vulkan "
                              << describe(pixel(v, d.first_x, d.first_y)) << ", opengl "
                              << describe(pixel(g, d.first_x, d.first_y));
    }
    std::cout << "[ image    ] " << what << ": " << all.pixels << " of " << v.width * v.height
              << " pixels differ by more than 2 levels (max " << all.max_channel << "; " << ambiguous
              << " ambiguous); " << covered << " pixels show particles\n";
    EXPECT_LE(all.pixels, covered / 200 + 2) << what << ": first difference at (" << all.first_x << ", "
                                             << all.first_y << "): vulkan "
                                             << describe(pixel(v, all.first_x, all.first_y)) << ", opengl "
                                             << describe(pixel(g, all.first_x, all.first_y));
  }
  std::unique_ptr<Backend> vulkan_, opengl_;
};

TEST_F(RenderCrossApiTest, PaperLookOfTheSameStateIsTheSameImage) {
  const Scene s = jittered_dam_break(2000);
  compare(s, DrawSettings{}, 0, "paper look, initial state");
  compare(s, DrawSettings{}, 3, "paper look, after 3 frames");
}

TEST_F(RenderCrossApiTest, ColouredOrbitViewOfA3DStateIsTheSameImage) {
  const Scene s = scene("dam_break_3d", Preset::physical, 1500);
  DrawSettings d;
  d.width = 400;
  d.height = 300;
  d.point_size = 4.0f;
  d.round_points = true;
  d.field = ColorField::pressure;
  d.range[0] = 0.0f;
  d.range[1] = static_cast<float>(s.config->rest_density * 9.81 * s.fluid_height);
  set_view_projection(d, orbit_view(s.config->box, OrbitCamera{}, d.width, d.height));
  compare(s, d, 2, "3D orbit, round points coloured by pressure, after 2 frames");
  d.field = ColorField::speed;
  d.range[1] = 0.05f;
  compare(s, d, 2, "3D orbit, coloured by speed, after 2 frames");
}

// The draw recorded without its compute -> vertex-input barrier (and the write-after-read one
// back) must be reported by synchronization validation, and fail a StrictBackendTest.
class RenderVulkanSyncTest : public StrictBackendTest {};

TEST_F(RenderVulkanSyncTest, ADrawWithoutItsBarriersIsReported) {
  if (!backend_available("vulkan")) GTEST_SKIP() << "no Vulkan device";
  vulkan::VulkanBackend backend(strict_options());
  vulkan::VulkanBackendTestPeer(backend).skip_draw_barriers();
  const Scene s = scene("dam_break", Preset::paper, 256);
  backend.load(s.config, s.initial);
  DrawSettings d;
  d.width = d.height = 64;
  backend.frames(3, d);  // one command buffer of 3 frames: draw, then the next frame's compute
  ::testing::TestPartResultArray failures;
  {
    ::testing::ScopedFakeTestPartResultReporter intercept(
        ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &failures);
    StrictBackendTest::TearDown();
  }
  ASSERT_GT(failures.size(), 0) << "synchronization validation reported nothing for a draw without barriers";
  bool raw = false, war = false;
  for (int i = 0; i < failures.size(); ++i) {
    const std::string m = failures.GetTestPartResult(i).message();
    EXPECT_NE(m.find("SYNC-HAZARD"), std::string::npos) << m;
    raw |= m.find("READ-AFTER-WRITE") != std::string::npos && m.find("VERTEX_ATTRIBUTE") != std::string::npos;
    war |= m.find("WRITE-AFTER-READ") != std::string::npos && m.find("VERTEX_ATTRIBUTE") != std::string::npos;
  }
  EXPECT_TRUE(raw) << "compute write -> vertex attribute read without a barrier was not reported";
  EXPECT_TRUE(war) << "vertex attribute read -> next compute write without a barrier was not reported";
}

}  // namespace
}  // namespace sph::test
