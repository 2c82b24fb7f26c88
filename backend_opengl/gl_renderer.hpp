#pragma once
// The OpenGL particle renderer: one GL program per colouring field and point shape from the
// shared draw SPIR-V (kernels/draw; glShaderBinary + glSpecializeShaderARB, as the kernels), a
// vertex array whose buffers are the simulation's own storage buffers (no copy, no host round
// trip), and an offscreen framebuffer (RGBA8 + depth renderbuffers) that read_image reads and
// the viewer blits to its window.
#include <array>
#include <cstdint>
#include <vector>

#include "backend_opengl/gl_objects.hpp"
#include "core/backend.hpp"
#include "kernels/draw/draw_shaders.hpp"

namespace sph::gl {

struct VertexArrayDeleter {
  void operator()(GLuint n) const { glDeleteVertexArrays(1, &n); }
};
struct FramebufferDeleter {
  void operator()(GLuint n) const { glDeleteFramebuffers(1, &n); }
};
struct RenderbufferDeleter {
  void operator()(GLuint n) const { glDeleteRenderbuffers(1, &n); }
};
using VertexArray = Object<VertexArrayDeleter>;
using Framebuffer = Object<FramebufferDeleter>;
using Renderbuffer = Object<RenderbufferDeleter>;

class ParticleRenderer {
 public:
  // Needs the backend's context current; checks that every entry point it calls is loaded.
  ParticleRenderer();

  // Throws InvalidInput / Unsupported for settings this context cannot draw.
  void check_settings(const DrawSettings& settings) const;
  // Sets up a run of draws with these settings: the offscreen framebuffer (resized to them), the
  // vertex array on the given buffers (the program's position buffer and the field's, see
  // draw::field_source) and the parameter block. Once per batch, not per frame.
  void prepare(const DrawSettings& settings, GLuint position_buffer, GLuint field_buffer,
               const std::vector<float>& outline_vertices);
  // Draws `n` particles as prepared. The caller has made the compute passes' writes visible to
  // vertex attribute fetches first.
  void draw(GLsizei n);
  // Copies the offscreen frame into the bound window's default framebuffer (the viewer).
  void blit_to_default_framebuffer() const;
  // The last frame, rows top to bottom.
  Image read_image() const;
  bool drawn() const { return drawn_; }

 private:
  GLuint program(ColorField field, bool round_points);
  ProgramObject link(std::uint32_t field, bool round_points) const;
  void ensure_target(std::uint32_t width, std::uint32_t height);

  float max_point_size_ = 1.0f;
  std::uint32_t max_image_size_ = 0;
  std::array<std::array<ProgramObject, 2>, 4> programs_;  // by ColorField, by round_points
  ProgramObject outline_program_;                         // lines coloured per vertex
  VertexArray vertex_array_;
  VertexArray outline_array_;
  Buffer outline_buffer_;
  GLsizei outline_vertices_ = 0;  // 0: no outline this batch
  Buffer uniforms_;
  Framebuffer framebuffer_;
  Renderbuffer color_, depth_;
  std::uint32_t width_ = 0, height_ = 0;
  GLuint prepared_program_ = 0;
  float background_[4] = {0, 0, 0, 0};
  bool drawn_ = false;
};

}  // namespace sph::gl
