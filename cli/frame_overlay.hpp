#pragma once
// What `sph render` adds to a frame after the backend drew it: a colour bar (the ramp from the
// range's low end at the bottom to its high end at the top, both values and the field's name beside
// it). Drawn on the CPU into the read-back image, so both APIs' frames get the same pixels.
#include <cstdint>

#include "core/backend.hpp"
#include "core/view.hpp"

namespace sph::cli {

// The colour bar's geometry in a settings.width x settings.height frame: a strip and its labels
// (the range's ends, the field's name) at the right edge.
struct ColorBarLayout {
  std::uint32_t scale = 1;          // text scale (stb_easy_font's glyphs, 1 = about 6 x 12 pixels a line)
  std::uint32_t total_width = 0;    // pixels the bar and its labels take at the right edge
  std::uint32_t strip_left = 0, strip_right = 0;  // strip columns [left, right)
  std::uint32_t strip_top = 0, strip_bottom = 0;  // strip rows [top, bottom), high values at the top
  std::uint32_t text_left = 0;      // first column of the labels
};
ColorBarLayout color_bar_layout(const DrawSettings& settings);

// The insets the frame keeps free: the colour bar's width on the right when settings.field is not
// none and `color_bar`, a margin of 2 % of the shorter side on every edge when `margin` (so that an
// outline drawn at the box's edges in a flat view stays inside the frame).
Insets frame_insets(const DrawSettings& settings, bool color_bar, bool margin);

// Draws the colour bar of `settings` (its field, range and background) into `image`, which must
// be settings.width x settings.height. Text is black on a light background, white on a dark one.
void draw_color_bar(Image& image, const DrawSettings& settings);

}  // namespace sph::cli
