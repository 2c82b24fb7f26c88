#include "cli/png.hpp"

#include <ostream>
#include <string>
#include <vector>

#include <zlib.h>

#include <cstdlib>

namespace {
// zlib at its best compression instead of stb's own deflate: paper frames (mostly one grey)
// come out about a third smaller, which matters for frames committed to the repository.
unsigned char* zlib_compress(unsigned char* data, int length, int* out_length, int /*quality*/) {
  uLongf size = compressBound(static_cast<uLong>(length));
  auto* out = static_cast<unsigned char*>(std::malloc(size));
  if (out == nullptr) return nullptr;
  if (compress2(out, &size, data, static_cast<uLong>(length), Z_BEST_COMPRESSION) != Z_OK) {
    std::free(out);
    return nullptr;
  }
  *out_length = static_cast<int>(size);
  return out;
}
}  // namespace

// The implementation lives in the header; its directory is a SYSTEM include, so the project's
// warning flags do not apply to stb's code.
#define STBIW_ZLIB_COMPRESS zlib_compress
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO  // only the in-memory writer: the file is written atomically below
#include <stb_image_write.h>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"

namespace sph::cli {

void write_png(const std::filesystem::path& path, const Image& image) {
  if (image.width == 0 || image.height == 0 || image.rgba.size() != std::size_t{image.width} * image.height * 4)
    throw Error(cat("cannot write ", path.string(), ": the image is empty or malformed"));
  std::vector<unsigned char> rgb(std::size_t{image.width} * image.height * 3);
  for (std::size_t p = 0, n = rgb.size() / 3; p < n; ++p)
    for (std::size_t c = 0; c < 3; ++c) rgb[3 * p + c] = image.rgba[4 * p + c];
  std::string encoded;
  auto append = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
  };
  const int ok = stbi_write_png_to_func(append, &encoded, static_cast<int>(image.width), static_cast<int>(image.height),
                                        3, rgb.data(), static_cast<int>(image.width * 3));
  if (ok == 0) throw Error(cat("stbi_write_png_to_func failed encoding ", path.string()));
  write_atomically(path, [&](std::ostream& out) { out.write(encoded.data(), static_cast<std::streamsize>(encoded.size())); });
}

}  // namespace sph::cli
