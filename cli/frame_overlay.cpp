#include "cli/frame_overlay.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <stb_easy_font.h>

namespace sph::cli {

namespace {

std::string number(float v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.4g", static_cast<double>(v));
  return text;
}

// stb_easy_font takes a mutable C string; its glyphs are in units of one pixel at scale 1.
std::uint32_t text_width(std::string text) { return static_cast<std::uint32_t>(stb_easy_font_width(text.data())); }

struct Labels {
  std::string high, low, name;
};
Labels labels(const DrawSettings& s) {
  return {number(s.range[1]), number(s.range[0]), std::string(to_string(s.field))};
}

void fill(Image& image, std::int64_t x0, std::int64_t y0, std::int64_t x1, std::int64_t y1,
          const std::array<std::uint8_t, 3>& rgb) {
  x0 = std::clamp<std::int64_t>(x0, 0, image.width);
  x1 = std::clamp<std::int64_t>(x1, 0, image.width);
  y0 = std::clamp<std::int64_t>(y0, 0, image.height);
  y1 = std::clamp<std::int64_t>(y1, 0, image.height);
  for (std::int64_t y = y0; y < y1; ++y)
    for (std::int64_t x = x0; x < x1; ++x) {
      std::uint8_t* p = &image.rgba[(static_cast<std::size_t>(y) * image.width + static_cast<std::size_t>(x)) * 4];
      p[0] = rgb[0], p[1] = rgb[1], p[2] = rgb[2], p[3] = 255;
    }
}

// Text with its top-left corner at (x, y) pixels, glyph units scaled by `scale`.
void draw_text(Image& image, const std::string& text, std::int64_t x, std::int64_t y, std::uint32_t scale,
               const std::array<std::uint8_t, 3>& rgb) {
  std::string copy = text;
  std::vector<char> quads(64 * 64 * std::max<std::size_t>(text.size(), 1));  // ~270 bytes a glyph
  const int n = stb_easy_font_print(0.0f, 0.0f, copy.data(), nullptr, quads.data(), static_cast<int>(quads.size()));
  for (int q = 0; q < n; ++q) {
    float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
    for (int v = 0; v < 4; ++v) {
      float xy[2];
      std::copy_n(reinterpret_cast<const float*>(&quads[static_cast<std::size_t>(q * 4 + v) * 16]), 2, xy);
      for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], xy[k]), hi[k] = std::max(hi[k], xy[k]);
    }
    const auto at = [scale](float u) { return static_cast<std::int64_t>(std::lround(u * static_cast<float>(scale))); };
    fill(image, x + at(lo[0]), y + at(lo[1]), x + at(hi[0]), y + at(hi[1]), rgb);
  }
}

}  // namespace

ColorBarLayout color_bar_layout(const DrawSettings& s) {
  ColorBarLayout l;
  const std::uint32_t shorter = std::min(s.width, s.height);
  l.scale = std::max(1u, static_cast<std::uint32_t>(std::lround(shorter / 500.0)));
  const std::uint32_t pad = 6 * l.scale, strip = 10 * l.scale, gap = 4 * l.scale;
  const Labels t = labels(s);
  const std::uint32_t values = std::max(text_width(t.high), text_width(t.low)) * l.scale;
  const std::uint32_t name = text_width(t.name) * l.scale;
  l.total_width = std::min(s.width, pad + std::max(strip + gap + values, name) + pad);
  l.strip_left = s.width - l.total_width + pad;
  l.strip_right = std::min(s.width, l.strip_left + strip);
  l.text_left = l.strip_right + gap;
  l.strip_top = static_cast<std::uint32_t>(0.15 * s.height);
  l.strip_bottom = std::max(l.strip_top + 1, static_cast<std::uint32_t>(0.85 * s.height));
  return l;
}

Insets frame_insets(const DrawSettings& s, bool color_bar, bool margin) {
  Insets in;
  if (margin) {
    const auto m = static_cast<std::uint32_t>(std::lround(0.02 * std::min(s.width, s.height)));
    in = {m, m, m, m};
  }
  if (color_bar && s.field != ColorField::none) in.right = std::max(in.right, color_bar_layout(s).total_width);
  return in;
}

void draw_color_bar(Image& image, const DrawSettings& s) {
  if (s.field == ColorField::none || image.width != s.width || image.height != s.height) return;
  const ColorBarLayout l = color_bar_layout(s);
  const float luminance = 0.2126f * s.background[0] + 0.7152f * s.background[1] + 0.0722f * s.background[2];
  const std::array<std::uint8_t, 3> ink = luminance > 0.5f ? std::array<std::uint8_t, 3>{0, 0, 0}
                                                          : std::array<std::uint8_t, 3>{255, 255, 255};
  const std::uint32_t rows = l.strip_bottom - l.strip_top;
  for (std::uint32_t r = 0; r < rows; ++r) {
    // Row r from the top: the ramp's high end at the top row, its low end at the bottom row.
    const double t = rows > 1 ? 1.0 - static_cast<double>(r) / (rows - 1) : 0.5;
    const std::array<float, 3> c = ramp_color(t);
    std::array<std::uint8_t, 3> rgb{};
    for (std::size_t k = 0; k < 3; ++k) rgb[k] = static_cast<std::uint8_t>(std::lround(std::clamp(c[k], 0.0f, 1.0f) * 255.0f));
    fill(image, l.strip_left, l.strip_top + r, l.strip_right, l.strip_top + r + 1, rgb);
  }
  // A one-pixel frame around the strip, in the text's colour.
  fill(image, l.strip_left - 1, l.strip_top - 1, l.strip_right + 1, l.strip_top, ink);
  fill(image, l.strip_left - 1, l.strip_bottom, l.strip_right + 1, l.strip_bottom + 1, ink);
  fill(image, l.strip_left - 1, l.strip_top, l.strip_left, l.strip_bottom, ink);
  fill(image, l.strip_right, l.strip_top, l.strip_right + 1, l.strip_bottom, ink);
  const Labels t = labels(s);
  const std::int64_t half_line = 5 * l.scale;  // a glyph is about 7 units tall from its line's top
  draw_text(image, t.high, l.text_left, static_cast<std::int64_t>(l.strip_top) - half_line / 2 - 1, l.scale, ink);
  draw_text(image, t.low, l.text_left, static_cast<std::int64_t>(l.strip_bottom) - half_line, l.scale, ink);
  draw_text(image, t.name, l.strip_left, static_cast<std::int64_t>(l.strip_top) - 4 * half_line, l.scale, ink);
}

}  // namespace sph::cli
