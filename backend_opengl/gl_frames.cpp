// OpenGLBackend's drawing: frame mode (one step + one draw per frame, timed like step()), a draw
// of the current state, the frame read back, and the viewer's window frames. The particles are
// read by the vertex stage straight from the storage buffers the kernels write.
#include <cstring>
#include <vector>

#include "backend_opengl/gl_error.hpp"
#include "backend_opengl/opengl_backend.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph {

gl::ParticleRenderer& OpenGLBackend::renderer() {
  if (!renderer_) renderer_ = std::make_unique<gl::ParticleRenderer>();
  return *renderer_;
}

void OpenGLBackend::prepare_draw(const DrawSettings& s) {
  auto buffer = [&](std::string_view name) -> GLuint {
    for (const auto& b : buffers_)
      if (b.layout.name == name) return b.buffer.get();
    throw Error(cat("opengl backend: the program has no '", name, "' buffer to draw from"));
  };
  const kernels::Params& p = program_->params();
  renderer().prepare(s, buffer(draw::kPositionBuffer), buffer(draw::field_source(s.field).buffer),
                     s.box_outline ? draw::box_outline_vertices(p.box_min, p.box_max, dimension_) : std::vector<float>{});
}

void OpenGLBackend::issue_draw() {
  // The kernels wrote the buffers through shader storage; the vertex stage fetches them as
  // attributes, which needs this bit (the paper's code issued GL_SHADER_STORAGE_BARRIER_BIT
  // here, which orders shader storage accesses only). A compute pass that writes what a draw
  // read needs no barrier in GL: write-after-read is ordered by the API.
  glMemoryBarrier(GL_VERTEX_ATTRIB_ARRAY_BARRIER_BIT);
  renderer_->draw(static_cast<GLsizei>(program_->params().n));
}

BatchTiming OpenGLBackend::frames(int k, const DrawSettings& s) {
  if (!program_) throw Error("opengl backend: frames before load");
  if (k < 0) throw InvalidInput(cat("frame count must not be negative (got ", k, ")"));
  context_->make_current();
  renderer().check_settings(s);
  prepare_draw(s);
  return timed_batch(k, [&] {
    issue_step();
    issue_draw();
  }, cat(k, " frames"));
}

void OpenGLBackend::draw(const DrawSettings& s) {
  if (!program_) throw Error("opengl backend: draw before load");
  context_->make_current();
  renderer().check_settings(s);
  prepare_draw(s);
  issue_draw();
  gl::check("drawing the particles (glMemoryBarrier/glDrawArrays)");
}

Image OpenGLBackend::read_image() {
  if (!renderer_ || !renderer_->drawn()) throw Error("opengl backend: read_image before any frame was drawn");
  context_->make_current();
  return renderer_->read_image();
}

void OpenGLBackend::draw_to_window(int steps, const DrawSettings& settings, std::uint32_t width,
                                   std::uint32_t height) {
  if (!program_) throw Error("opengl backend: draw before load");
  if (steps < 0) throw InvalidInput(cat("step count must not be negative (got ", steps, ")"));
  if (width == 0 || height == 0) return;  // minimised
  context_->make_current();
  DrawSettings s = settings;
  s.width = width;
  s.height = height;
  renderer().check_settings(s);
  if (steps > 0) {
    bind_buffers();
    for (int i = 0; i < steps; ++i) issue_step();
  }
  prepare_draw(s);
  issue_draw();
  renderer_->blit_to_default_framebuffer();
  gl::check("a viewer frame (glDispatchCompute/glDrawArrays/glBlitNamedFramebuffer)");
}

}  // namespace sph
