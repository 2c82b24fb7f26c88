// The particle draw of each GPU backend against an independent expectation: a sparse known state
// (a few particles at known places) must give exactly the pixels a CPU rasteriser of the API's
// point rule gives, in the right colours (the stated one, or the field's ramp colour over the
// stated range), the right way up, with the nearer particle in front in 3D. Every test runs with
// Vulkan validation (synchronization included) and KHR_debug, and fails on any message.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/view.hpp"
#include "kernels/draw/draw_shaders.hpp"
#include "tests/render_support.hpp"

namespace sph::test {
namespace {

class RenderImageTest : public StrictBackendTest, public ::testing::WithParamInterface<std::string> {
 protected:
  std::unique_ptr<Backend> make() {
    auto b = make_backend_or_skip(GetParam());
    if (!b) return nullptr;
    EXPECT_TRUE(b->can_draw());
    return b;
  }
};

// A deliberately non-square frame, colours whose channels all differ, and particles near the
// corners: a transposed, upside-down or channel-swapped image cannot match.
DrawSettings sparse_settings() {
  DrawSettings s;
  s.width = 80;
  s.height = 60;
  s.point_size = 5.0f;
  const float bg[4] = {0.1f, 0.3f, 0.6f, 1.0f}, fg[4] = {0.9f, 0.5f, 0.2f, 1.0f};
  std::copy(bg, bg + 4, s.background);
  std::copy(fg, fg + 4, s.color);
  return s;
}

// Every pixel as the reference says (one level of rounding: float -> 8-bit conversion may
// truncate or round). These states put point centres on pixel centres, where no pixel is
// ambiguous; the orbit test, which cannot, skips the few that are.
void expect_matches(const Image& got, const ReferenceImage& reference, const std::string& what) {
  const Image& want = reference.image;
  ASSERT_EQ(got.width, want.width) << what;
  ASSERT_EQ(got.height, want.height) << what;
  ASSERT_EQ(got.rgba.size(), want.rgba.size()) << what;
  EXPECT_LE(reference.ambiguous_count(), want.width * want.height / 100) << what;
  const ImageDifference d = difference(got, want, 1, &reference.ambiguous);
  EXPECT_EQ(d.pixels, 0u) << what << ": " << d.pixels << " pixels differ, first at (" << d.first_x << ", "
                          << d.first_y << "): got " << describe(pixel(got, d.first_x, d.first_y)) << ", expected "
                          << describe(pixel(want, d.first_x, d.first_y));
}

TEST_P(RenderImageTest, SparseStateGivesTheExpectedPixels) {
  auto backend = make();
  if (!backend) GTEST_SKIP() << GetParam() << " has no device here";
  const DrawSettings s = sparse_settings();
  // Point centres on pixel centres, so no pixel centre lies on a point's edge (where the APIs'
  // tie rules would decide): (col, row) from the top left.
  const std::vector<std::pair<int, int>> at = {{10, 8}, {70, 8}, {10, 50}, {40, 30}, {65, 47}, {2, 2}};
  std::vector<glm::dvec3> positions;
  for (auto [i, j] : at) positions.push_back(pixel_centre(i, j, s.width, s.height));
  positions.push_back({3.0, 0.0, 0.0});  // outside the view: clipped away
  const Scene sc = state_with(positions);
  backend->load(sc.config, sc.initial);
  backend->draw(s);
  const Image image = backend->read_image();
  const ReferenceImage reference =
      reference_points(s, sc.initial, std::vector<Rgba>(positions.size(), rgba(s.color)));
  EXPECT_EQ(reference.ambiguous_count(), 0u) << "the test's points should sit on pixel centres";
  expect_matches(image, reference, "sparse state");
  // Spelled out for the first particle: the 5 x 5 block around (10, 8) and nothing beyond it.
  EXPECT_LE(channel_distance(pixel(image, 8, 6), rgba(s.color)), 1);
  EXPECT_LE(channel_distance(pixel(image, 12, 10), rgba(s.color)), 1);
  EXPECT_LE(channel_distance(pixel(image, 13, 8), rgba(s.background)), 1);
  EXPECT_LE(channel_distance(pixel(image, 10, 5), rgba(s.background)), 1);
  // The top row belongs to the particle near the top (y = +1 is up in DrawSettings' view).
  EXPECT_LE(channel_distance(pixel(image, 2, 0), rgba(s.color)), 1);
  EXPECT_LE(channel_distance(pixel(image, 2, s.height - 1), rgba(s.background)), 1);

  // Drawing reads the state and changes nothing in it.
  const ParticleState after = backend->read_state();
  for (std::size_t i = 0; i < positions.size(); ++i)
    EXPECT_NEAR(glm::length(after.position[i] - sc.initial.position[i]), 0.0, 1e-6) << i;
}

TEST_P(RenderImageTest, FieldColoursFollowTheRampOverTheStatedRange) {
  auto backend = make();
  if (!backend) GTEST_SKIP() << GetParam() << " has no device here";
  DrawSettings s = sparse_settings();
  std::vector<glm::dvec3> positions, velocities;
  const std::vector<double> t = {0.0, 0.125, 0.25, 0.5, 0.6, 0.75, 1.0, 1.7, -0.4};  // beyond the ends: clamped
  s.range[0] = 2.0f;
  s.range[1] = 6.0f;
  const double lo = 2.0, hi = 6.0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    positions.push_back(pixel_centre(6.0 + 8.0 * k, 20.0, s.width, s.height));
    const double speed = lo + t[k] * (hi - lo);
    velocities.push_back(glm::dvec3(0.6, -0.8, 0.0) * speed);  // |v| = speed
  }
  Scene sc = state_with(positions, 2, velocities);
  for (std::size_t k = 0; k < t.size(); ++k) {
    sc.initial.density[k] = lo + t[k] * (hi - lo);
    sc.initial.pressure[k] = hi - t[k] * (hi - lo);  // reversed: not a copy of density
  }
  backend->load(sc.config, sc.initial);
  for (ColorField field : {ColorField::speed, ColorField::density, ColorField::pressure}) {
    s.field = field;
    backend->draw(s);
    std::vector<Rgba> colors;
    for (std::size_t k = 0; k < t.size(); ++k)
      colors.push_back(rgb(ramp_color(field == ColorField::pressure ? 1.0 - t[k] : t[k])));
    expect_matches(backend->read_image(), reference_points(s, sc.initial, colors),
                   std::string("coloured by ") + std::string(to_string(field)));
  }
}

TEST_P(RenderImageTest, RoundPointsAreDiscs) {
  auto backend = make();
  if (!backend) GTEST_SKIP() << GetParam() << " has no device here";
  DrawSettings s = sparse_settings();
  s.point_size = 9.0f;
  s.round_points = true;
  const Scene sc = state_with({pixel_centre(20, 20, s.width, s.height), pixel_centre(50, 30, s.width, s.height)});
  backend->load(sc.config, sc.initial);
  backend->draw(s);
  const Image image = backend->read_image();
  // Centred on a pixel, the disc of radius 4.5 has no pixel centre on its rim (20.25 is not a sum
  // of two squared integers), so the reference decides every pixel.
  const ReferenceImage reference = reference_points(s, sc.initial, {rgba(s.color), rgba(s.color)});
  EXPECT_EQ(reference.ambiguous_count(), 0u);
  expect_matches(image, reference, "round points");
  EXPECT_LE(channel_distance(pixel(image, 16, 16), rgba(s.background)), 1) << "a square point's corner";
  EXPECT_LE(channel_distance(pixel(image, 20, 16), rgba(s.color)), 1);
}

TEST_P(RenderImageTest, OrbitCameraPutsParticlesWhereTheCameraProjectsThemNearestInFront) {
  auto backend = make();
  if (!backend) GTEST_SKIP() << GetParam() << " has no device here";
  DrawSettings s;
  s.width = 96;
  s.height = 72;
  s.point_size = 3.0f;
  s.field = ColorField::speed;
  s.range[0] = 0.0f;
  s.range[1] = 1.0f;
  const Scene probe = state_with({glm::dvec3(0.0)}, 3);
  OrbitCamera camera;
  camera.yaw_deg = 30.0;
  camera.pitch_deg = 20.0;
  const glm::mat4 m = orbit_view(probe.config->box, camera, s.width, s.height);
  set_view_projection(s, m);
  // Two particles on one line of sight (same pixel, different depths), the far one last in the
  // buffer so that only a depth test keeps the near one in front; and two elsewhere.
  const glm::dvec3 centre = (probe.config->box.min + probe.config->box.max) * 0.5;
  const glm::dvec3 near_point = centre + glm::dvec3(0.1, 0.05, 0.1);
  const PixelPosition near_px = project_to_pixel(m, near_point, s.width, s.height);
  // The far point: further along the ray from the eye through the near one.
  const glm::mat4 inv = glm::inverse(m);
  auto unproject = [&](double x, double y, double depth) {
    const glm::dvec4 ndc(2.0 * x / s.width - 1.0, 1.0 - 2.0 * y / s.height, 2.0 * depth - 1.0, 1.0);
    const glm::dvec4 w = glm::dmat4(inv) * ndc;
    return glm::dvec3(w) / w.w;
  };
  const glm::dvec3 far_point = unproject(near_px.x, near_px.y, near_px.depth + 0.5 * (1.0 - near_px.depth));
  ASSERT_GT(project_to_pixel(m, far_point, s.width, s.height).depth, near_px.depth + 1e-3);
  const std::vector<glm::dvec3> positions = {near_point, far_point, probe.config->box.min * 0.5 + centre * 0.5,
                                             probe.config->box.max * 0.6 + centre * 0.4};
  const std::vector<glm::dvec3> velocities = {{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 0.5, 0.0}, {0.0, 0.0, 0.75}};
  const Scene sc = state_with(positions, 3, velocities);
  backend->load(sc.config, sc.initial);
  backend->draw(s);
  const Image image = backend->read_image();
  std::vector<Rgba> colors;
  for (const auto& v : velocities) colors.push_back(rgb(ramp_color(glm::length(v))));
  // Off pixel centres here: the few pixels whose centres lie within 1/64 pixel of a point's edge
  // are left out (ReferenceImage::ambiguous).
  expect_matches(image, reference_points(s, sc.initial, colors), "orbit view");
  // The near (slow: the ramp's start) particle hides the far (fast) one behind it.
  const auto cx = static_cast<std::uint32_t>(near_px.x), cy = static_cast<std::uint32_t>(near_px.y);
  EXPECT_LE(channel_distance(pixel(image, cx, cy), rgb(ramp_color(0.0))), 1) << "the far particle is in front";
}

TEST_P(RenderImageTest, BoxOutlineIsDrawnAndParticlesCoverIt) {
  auto backend = make();
  if (!backend) GTEST_SKIP() << GetParam() << " has no device here";
  DrawSettings s = sparse_settings();
  s.box_outline = true;
  // The paper's box [-1, 1]^2 at 80 % of the frame: its edges at x = 8 and 72, y = 6 and 54 px.
  set_view_projection(s, glm::mat4(glm::vec4(0.8f, 0, 0, 0), glm::vec4(0, 0.8f, 0, 0), glm::vec4(0, 0, 1, 0),
                                   glm::vec4(0, 0, 0, 1)));
  // One particle on the left edge (pixel centre (8.5, 30.5) in the scaled view), one inside.
  const Scene sc = state_with({{-1.0, 0.0 - 0.5 / 30.0 / 0.8, 0.0}, {0.0, 0.0, 0.0}});
  backend->load(sc.config, sc.initial);
  backend->draw(s);
  const Image image = backend->read_image();
  const Rgba grey = rgba(draw::kOutlineColor), bg = rgba(s.background), fg = rgba(s.color);
  // Every column of the top and bottom edges, every row of the left and right ones, shows the
  // outline within a pixel of where it belongs (the APIs' line rules differ by that much).
  auto near_grey = [&](std::uint32_t x, std::uint32_t y, bool along_x) {
    for (int d = -1; d <= 1; ++d) {
      const std::uint32_t px = along_x ? x : x + d, py = along_x ? y + d : y;
      if (channel_distance(pixel(image, px, py), grey) <= 1) return true;
    }
    return false;
  };
  int missing = 0;
  for (std::uint32_t x = 12; x < 68; ++x) missing += !near_grey(x, 6, true) + !near_grey(x, 53, true);
  for (std::uint32_t y = 10; y < 50; ++y) {
    if (y >= 27 && y <= 33) continue;  // under the particle on the left edge
    missing += !near_grey(8, y, false) + !near_grey(71, y, false);
  }
  EXPECT_EQ(missing, 0);
  EXPECT_LE(channel_distance(pixel(image, 8, 30), fg), 1) << "the particle on the edge is drawn over the outline";
  EXPECT_LE(channel_distance(pixel(image, 40, 20), bg), 1) << "inside the box stays background";
  EXPECT_LE(channel_distance(pixel(image, 3, 3), bg), 1) << "outside the box stays background";
}

TEST_P(RenderImageTest, BadSettingsAndOrderAreRefusedWithAClearError) {
  auto backend = make();
  if (!backend) GTEST_SKIP() << GetParam() << " has no device here";
  EXPECT_THROW(backend->read_image(), Error);  // nothing drawn yet
  EXPECT_THROW(backend->draw(DrawSettings{}), Error);  // nothing loaded
  const Scene sc = scene("dam_break", Preset::paper, 200);
  backend->load(sc.config, sc.initial);
  EXPECT_THROW(backend->read_image(), Error);
  DrawSettings empty;
  empty.width = 0;
  EXPECT_THROW(backend->draw(empty), InvalidInput);
  DrawSettings no_size;
  no_size.point_size = 0.0f;
  EXPECT_THROW(backend->frames(1, no_size), InvalidInput);
  DrawSettings same_range;
  same_range.field = ColorField::density;
  same_range.range[0] = same_range.range[1] = 3.0f;
  EXPECT_THROW(backend->draw(same_range), InvalidInput);
  DrawSettings huge_points;
  huge_points.point_size = 1e6f;
  try {
    backend->draw(huge_points);
    ADD_FAILURE() << "a point size of 1e6 was accepted";
  } catch (const Unsupported& e) {
    EXPECT_NE(std::string(e.what()).find("exceeds this device's largest point"), std::string::npos) << e.what();
  }
  DrawSettings huge_image;
  huge_image.width = 1u << 20;
  EXPECT_THROW(backend->draw(huge_image), Unsupported);
  // After the refusals the backend still draws.
  DrawSettings small;
  small.width = small.height = 32;
  backend->draw(small);
  EXPECT_EQ(backend->read_image().width, 32u);
}

INSTANTIATE_TEST_SUITE_P(Api, RenderImageTest, ::testing::ValuesIn(api_backends()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

TEST(RenderImageCpuTest, TheCpuReferenceCannotDraw) {
  auto cpu = BackendRegistry::instance().create("cpu");
  EXPECT_FALSE(cpu->can_draw());
  EXPECT_THROW(cpu->frames(1, DrawSettings{}), Unsupported);
  EXPECT_THROW(cpu->draw(DrawSettings{}), Unsupported);
  EXPECT_THROW(cpu->read_image(), Unsupported);
}

}  // namespace
}  // namespace sph::test
