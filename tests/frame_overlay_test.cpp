// What sph render adds to its frames, against independent expectations: a camera moved into a
// region of the frame puts every point exactly where the same camera puts it in an image of the
// region's size, shifted by the insets (flat and perspective cameras); the colour bar's strip
// shows the ramp from the range's low end at the bottom to its high end at the top, its labels
// are drawn in the ink that contrasts with the background, and nothing outside the bar changes.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

#include <gtest/gtest.h>

#include "cli/frame_overlay.hpp"
#include "core/view.hpp"

namespace sph::test {
namespace {
using namespace sph::cli;

Box unit_box_3d() {
  Box b;
  b.min = {-1.0, -0.5, -0.25};
  b.max = {1.5, 1.0, 0.75};
  return b;
}

TEST(FrameOverlay, ACameraMovedIntoARegionShiftsItsImageByTheInsets) {
  const std::uint32_t w = 640, h = 480;
  const Insets in{17, 9, 120, 31};
  const std::uint32_t iw = inner_width(w, in), ih = inner_height(h, in);
  ASSERT_EQ(iw, 640u - 17u - 120u);
  ASSERT_EQ(ih, 480u - 9u - 31u);
  const Box box = unit_box_3d();
  for (const bool perspective : {false, true}) {
    const glm::mat4 inner = perspective ? orbit_view(box, OrbitCamera{}, iw, ih) : ortho_box_view(box, iw, ih);
    const glm::mat4 whole = into_region(inner, in, w, h);
    for (const glm::dvec3 p : {box.min, box.max, glm::dvec3(0.3, 0.2, 0.1), glm::dvec3(-0.9, 0.95, 0.7)}) {
      const PixelPosition a = project_to_pixel(inner, p, iw, ih), b = project_to_pixel(whole, p, w, h);
      EXPECT_NEAR(b.x, a.x + in.left, 1e-3) << (perspective ? "orbit" : "ortho");
      EXPECT_NEAR(b.y, a.y + in.top, 1e-3) << (perspective ? "orbit" : "ortho");
      EXPECT_NEAR(b.depth, a.depth, 1e-6);
    }
  }
}

TEST(FrameOverlay, InsetsThatLeaveNothingKeepOnePixel) {
  EXPECT_EQ(inner_width(100, Insets{60, 0, 60, 0}), 1u);
  EXPECT_EQ(inner_height(10, Insets{0, 5, 0, 5}), 1u);
}

DrawSettings coloured(std::uint32_t w, std::uint32_t h, float grey) {
  DrawSettings s;
  s.width = w;
  s.height = h;
  s.field = ColorField::pressure;
  s.range[0] = -3.0f;
  s.range[1] = 12.5f;
  std::fill(s.background, s.background + 3, grey);
  return s;
}

Image blank(const DrawSettings& s, std::uint8_t grey) {
  Image image{s.width, s.height, std::vector<std::uint8_t>(std::size_t{s.width} * s.height * 4, grey)};
  for (std::size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 255;
  return image;
}

std::array<int, 3> at(const Image& image, std::uint32_t x, std::uint32_t y) {
  const std::uint8_t* p = &image.rgba[(std::size_t{y} * image.width + x) * 4];
  return {p[0], p[1], p[2]};
}

void expect_ramp(const Image& image, std::uint32_t x, std::uint32_t y, double t) {
  const std::array<float, 3> want = ramp_color(t);
  const std::array<int, 3> got = at(image, x, y);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], static_cast<double>(want[k]) * 255.0, 1.0) << "t = " << t << " channel " << k;
}

TEST(FrameOverlay, TheColorBarShowsTheRampLowAtTheBottomAndChangesNothingElse) {
  const DrawSettings s = coloured(800, 600, 0.92f);
  Image image = blank(s, 235);
  const Image before = image;
  draw_color_bar(image, s);
  const ColorBarLayout l = color_bar_layout(s);
  ASSERT_GT(l.total_width, 0u);
  ASSERT_LT(l.total_width, s.width / 4);  // a bar, not a panel
  ASSERT_GT(l.strip_bottom, l.strip_top + 100);
  const std::uint32_t x = (l.strip_left + l.strip_right) / 2;
  expect_ramp(image, x, l.strip_top, 1.0);
  expect_ramp(image, x, l.strip_bottom - 1, 0.0);
  const std::uint32_t rows = l.strip_bottom - l.strip_top;
  expect_ramp(image, x, l.strip_top + (rows - 1) / 2, 1.0 - static_cast<double>((rows - 1) / 2) / (rows - 1));
  // Outside the bar's columns every pixel is as it was.
  std::size_t changed_outside = 0, ink = 0;
  for (std::uint32_t yy = 0; yy < s.height; ++yy)
    for (std::uint32_t xx = 0; xx < s.width; ++xx) {
      if (at(image, xx, yy) == at(before, xx, yy)) continue;
      if (xx < s.width - l.total_width) ++changed_outside;
      if (xx >= l.text_left && at(image, xx, yy) == std::array<int, 3>{0, 0, 0}) ++ink;
    }
  EXPECT_EQ(changed_outside, 0u);
  // The two values ("12.5", "-3") and the field's name are drawn, in black on a light background.
  EXPECT_GT(ink, 40u);
}

TEST(FrameOverlay, OnADarkBackgroundTheLabelsAreWhite) {
  const DrawSettings s = coloured(400, 400, 0.05f);
  Image image = blank(s, 13);
  draw_color_bar(image, s);
  const ColorBarLayout l = color_bar_layout(s);
  std::size_t white = 0, black = 0;
  for (std::uint32_t yy = 0; yy < s.height; ++yy)
    for (std::uint32_t xx = l.text_left; xx < s.width; ++xx) {
      white += at(image, xx, yy) == std::array<int, 3>{255, 255, 255};
      black += at(image, xx, yy) == std::array<int, 3>{0, 0, 0};
    }
  EXPECT_GT(white, 20u);
  EXPECT_EQ(black, 0u);
}

TEST(FrameOverlay, AnUncolouredFrameGetsNoBarAndNoInset) {
  DrawSettings s = coloured(300, 200, 0.92f);
  s.field = ColorField::none;
  Image image = blank(s, 235);
  const Image before = image;
  draw_color_bar(image, s);
  EXPECT_EQ(image.rgba, before.rgba);
  EXPECT_EQ(frame_insets(s, true, false).right, 0u);
  s.field = ColorField::speed;
  EXPECT_EQ(frame_insets(s, true, false).right, color_bar_layout(s).total_width);
  EXPECT_EQ(frame_insets(s, false, false).right, 0u);
  const Insets m = frame_insets(s, false, true);  // 2 % of the shorter side on every edge
  EXPECT_EQ(m.left, 4u);
  EXPECT_EQ(m.top, 4u);
  EXPECT_EQ(m.bottom, 4u);
}

}  // namespace
}  // namespace sph::test
