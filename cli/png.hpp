#pragma once
// PNG output of rendered frames (stb_image_write from Debian's libstb-dev), written atomically.
#include <filesystem>

#include "core/backend.hpp"

namespace sph::cli {

// RGB (the alpha channel of a frame is always opaque, so it is left out: smaller files).
void write_png(const std::filesystem::path& path, const Image& image);

}  // namespace sph::cli
