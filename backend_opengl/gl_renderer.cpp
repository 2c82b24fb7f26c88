#include "backend_opengl/gl_renderer.hpp"

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "backend_opengl/gl_error.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::gl {

namespace {

// Every GL entry point beyond GL 1.1 the renderer calls; the backend's loader checks its own.
void require_entry_points() {
  struct EntryPoint {
    const char* name;
    const void* pointer;
  };
#define SPH_GL_FN(f) EntryPoint{#f, reinterpret_cast<const void*>(f)}
  const EntryPoint all[] = {
      SPH_GL_FN(glCreateVertexArrays), SPH_GL_FN(glDeleteVertexArrays), SPH_GL_FN(glBindVertexArray),
      SPH_GL_FN(glVertexArrayVertexBuffer), SPH_GL_FN(glVertexArrayAttribFormat),
      SPH_GL_FN(glVertexArrayAttribBinding), SPH_GL_FN(glEnableVertexArrayAttrib),
      SPH_GL_FN(glCreateFramebuffers), SPH_GL_FN(glDeleteFramebuffers), SPH_GL_FN(glBindFramebuffer),
      SPH_GL_FN(glNamedFramebufferRenderbuffer), SPH_GL_FN(glCheckNamedFramebufferStatus),
      SPH_GL_FN(glNamedFramebufferReadBuffer), SPH_GL_FN(glNamedFramebufferDrawBuffer),
      SPH_GL_FN(glClearNamedFramebufferfv), SPH_GL_FN(glBlitNamedFramebuffer), SPH_GL_FN(glCreateRenderbuffers),
      SPH_GL_FN(glDeleteRenderbuffers), SPH_GL_FN(glNamedRenderbufferStorage), SPH_GL_FN(glNamedBufferSubData),
      SPH_GL_FN(glPointParameteri), SPH_GL_FN(glShaderBinary), SPH_GL_FN(glSpecializeShaderARB),
      SPH_GL_FN(glMemoryBarrier), SPH_GL_FN(glClipControl)};
#undef SPH_GL_FN
  std::string missing;
  for (const auto& e : all)
    if (e.pointer == nullptr) missing += cat(missing.empty() ? "" : ", ", e.name);
  if (!missing.empty()) throw Unsupported(cat("drawing needs OpenGL entry points this context lacks: ", missing));
}

std::string one_line(std::string log) {
  while (!log.empty() && (log.back() == '\n' || log.back() == '\0' || log.back() == ' ')) log.pop_back();
  for (char& c : log)
    if (c == '\n' || c == '\r') c = ' ';
  return log.empty() ? "(empty info log)" : log;
}

// One stage from SPIR-V, specialised; the shader object goes once the program is linked.
Shader specialised_shader(GLenum stage, const char* name, std::span<const std::uint32_t> spirv, std::uint32_t id,
                          std::uint32_t value) {
  Shader shader(glCreateShader(stage));
  check(cat("glCreateShader for ", name));
  if (!shader) throw Error(cat("glCreateShader returned 0 for ", name));
  const GLuint s = shader.get();
  glShaderBinary(1, &s, GL_SHADER_BINARY_FORMAT_SPIR_V_ARB, spirv.data(), static_cast<GLsizei>(spirv.size_bytes()));
  check(cat("glShaderBinary(GL_SHADER_BINARY_FORMAT_SPIR_V_ARB) for ", name));
  glSpecializeShaderARB(s, "main", 1, &id, &value);
  const std::string errors = take_errors();
  GLint compiled = GL_FALSE;
  glGetShaderiv(s, GL_COMPILE_STATUS, &compiled);
  if (compiled != GL_TRUE || !errors.empty()) {
    GLint length = 0;
    glGetShaderiv(s, GL_INFO_LOG_LENGTH, &length);
    std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
    glGetShaderInfoLog(s, length, nullptr, log.data());
    throw Error(cat("glSpecializeShaderARB(\"main\") failed for ", name, ": ", errors.empty() ? "" : errors + "; ",
                    "info log: ", one_line(std::move(log))));
  }
  return shader;
}

}  // namespace

ParticleRenderer::ParticleRenderer() {
  require_entry_points();
  GLfloat range[2] = {1.0f, 1.0f};
  glGetFloatv(GL_POINT_SIZE_RANGE, range);
  max_point_size_ = range[1];
  GLint renderbuffer = 0, viewport[2] = {0, 0};
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &renderbuffer);
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, viewport);
  max_image_size_ = static_cast<std::uint32_t>(std::max(0, std::min({renderbuffer, viewport[0], viewport[1]})));
  check("glGetFloatv(GL_POINT_SIZE_RANGE) / glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, GL_MAX_VIEWPORT_DIMS)");

  GLuint vao = 0;
  glCreateVertexArrays(1, &vao);
  vertex_array_ = VertexArray(vao);
  for (GLuint location : {draw::kPositionLocation, draw::kFieldLocation}) {
    glEnableVertexArrayAttrib(vao, location);
    glVertexArrayAttribBinding(vao, location, location);  // one buffer binding per attribute
  }
  glVertexArrayAttribFormat(vao, draw::kPositionLocation, 4, GL_FLOAT, GL_FALSE, 0);
  GLuint ubo = 0;
  glCreateBuffers(1, &ubo);
  uniforms_ = Buffer(ubo);
  glNamedBufferStorage(ubo, sizeof(draw::DrawParams), nullptr, GL_DYNAMIC_STORAGE_BIT);
  check("glCreateVertexArrays / glNamedBufferStorage (the particle draw's vertex array and parameter block)");
}

void ParticleRenderer::check_settings(const DrawSettings& s) const {
  draw::check_settings(s, max_image_size_, max_point_size_);
}

GLuint ParticleRenderer::program(ColorField field, bool round_points) {
  ProgramObject& slot = programs_.at(static_cast<std::size_t>(field)).at(round_points ? 1 : 0);
  if (!slot) slot = link(static_cast<std::uint32_t>(field), round_points);
  return slot.get();
}

ProgramObject ParticleRenderer::link(std::uint32_t field, bool round_points) const {
  const Shader vertex =
      specialised_shader(GL_VERTEX_SHADER, "particles.vert", draw::vertex_spirv(), draw::kSpecField, field);
  const Shader fragment = specialised_shader(GL_FRAGMENT_SHADER, "particles.frag", draw::fragment_spirv(),
                                             draw::kSpecRoundPoints, round_points ? 1u : 0u);
  ProgramObject p(glCreateProgram());
  if (!p) throw Error("glCreateProgram returned 0 for the particle draw");
  glAttachShader(p.get(), vertex.get());
  glAttachShader(p.get(), fragment.get());
  glLinkProgram(p.get());
  GLint linked = GL_FALSE;
  glGetProgramiv(p.get(), GL_LINK_STATUS, &linked);
  glDetachShader(p.get(), vertex.get());
  glDetachShader(p.get(), fragment.get());
  const std::string errors = take_errors();
  if (linked != GL_TRUE || !errors.empty()) {
    GLint length = 0;
    glGetProgramiv(p.get(), GL_INFO_LOG_LENGTH, &length);
    std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
    glGetProgramInfoLog(p.get(), length, nullptr, log.data());
    throw Error(cat("glLinkProgram failed for the particle draw: ", errors.empty() ? "" : errors + "; ",
                    "info log: ", one_line(std::move(log))));
  }
  return p;
}

void ParticleRenderer::ensure_target(std::uint32_t width, std::uint32_t height) {
  if (framebuffer_ && width == width_ && height == height_) return;
  framebuffer_.reset();
  color_.reset();
  depth_.reset();
  GLuint names[2] = {0, 0};
  glCreateRenderbuffers(2, names);
  color_ = Renderbuffer(names[0]);
  depth_ = Renderbuffer(names[1]);
  const auto w = static_cast<GLsizei>(width), h = static_cast<GLsizei>(height);
  glNamedRenderbufferStorage(names[0], GL_RGBA8, w, h);
  glNamedRenderbufferStorage(names[1], GL_DEPTH_COMPONENT32F, w, h);
  GLuint fb = 0;
  glCreateFramebuffers(1, &fb);
  framebuffer_ = Framebuffer(fb);
  glNamedFramebufferRenderbuffer(fb, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, names[0]);
  glNamedFramebufferRenderbuffer(fb, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, names[1]);
  glNamedFramebufferDrawBuffer(fb, GL_COLOR_ATTACHMENT0);
  glNamedFramebufferReadBuffer(fb, GL_COLOR_ATTACHMENT0);
  check(cat("creating the ", width, " x ", height, " offscreen framebuffer (RGBA8 + DEPTH_COMPONENT32F renderbuffers)"));
  const GLenum status = glCheckNamedFramebufferStatus(fb, GL_DRAW_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    throw Unsupported(cat("the ", width, " x ", height, " offscreen framebuffer is incomplete (status 0x", std::hex,
                          status, ")"));
  width_ = width;
  height_ = height;
  drawn_ = false;
}

void ParticleRenderer::prepare(const DrawSettings& s, GLuint position_buffer, GLuint field_buffer,
                               const std::vector<float>& outline) {
  ensure_target(s.width, s.height);
  const GLuint vao = vertex_array_.get();
  const draw::FieldSource source = draw::field_source(s.field);
  glVertexArrayVertexBuffer(vao, draw::kPositionLocation, position_buffer, 0, 16);
  glVertexArrayVertexBuffer(vao, draw::kFieldLocation, field_buffer, 0, static_cast<GLsizei>(4 * source.components));
  glVertexArrayAttribFormat(vao, draw::kFieldLocation, static_cast<GLint>(source.components), GL_FLOAT, GL_FALSE, 0);
  const draw::DrawParams params = draw::make_params(s, draw::ClipConvention::opengl_upper_left);
  glNamedBufferSubData(uniforms_.get(), 0, sizeof(params), &params);
  glBindBufferBase(GL_UNIFORM_BUFFER, draw::kDrawParamsBinding, uniforms_.get());
  prepared_program_ = program(s.field, s.round_points);
  std::copy(s.background, s.background + 4, background_);
  outline_vertices_ = 0;
  if (s.box_outline) {
    if (!outline_program_) outline_program_ = link(draw::kFieldVertexColor, false);
    if (!outline_array_) {
      GLuint names[1] = {0};
      glCreateVertexArrays(1, names);
      outline_array_ = VertexArray(names[0]);
      for (GLuint location : {draw::kPositionLocation, draw::kFieldLocation}) {
        glEnableVertexArrayAttrib(names[0], location);
        glVertexArrayAttribBinding(names[0], location, 0);  // one interleaved buffer
      }
      glVertexArrayAttribFormat(names[0], draw::kPositionLocation, 4, GL_FLOAT, GL_FALSE, 0);
      glVertexArrayAttribFormat(names[0], draw::kFieldLocation, 4, GL_FLOAT, GL_FALSE, 16);
    }
    // The box may change with every load: a small buffer made again each batch.
    GLuint b = 0;
    glCreateBuffers(1, &b);
    outline_buffer_ = Buffer(b);
    glNamedBufferStorage(b, static_cast<GLsizeiptr>(outline.size() * sizeof(float)), outline.data(), 0);
    glVertexArrayVertexBuffer(outline_array_.get(), 0, b, 0, static_cast<GLsizei>(draw::kOutlineStride));
    outline_vertices_ = static_cast<GLsizei>(outline.size() * sizeof(float) / draw::kOutlineStride);
  }

  // Fixed state; the kernels change none of it. Vulkan's window conventions (see
  // draw::ClipConvention): window y grows down the image, depth in [0, 1]. LESS_OR_EQUAL: the
  // last drawn point wins in 2D (equal depths), the nearest in 3D, the same rule as the Vulkan
  // renderer. The shader sets the point size; a sprite's t = 0 is at the lowest window y, which
  // is now the image's top, as in Vulkan.
  glClipControl(GL_UPPER_LEFT, GL_ZERO_TO_ONE);
  glViewport(0, 0, static_cast<GLsizei>(s.width), static_cast<GLsizei>(s.height));
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_TRUE);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glEnable(GL_PROGRAM_POINT_SIZE);
  glPointParameteri(GL_POINT_SPRITE_COORD_ORIGIN, GL_LOWER_LEFT);
  check("preparing the particle draw (vertex array, parameter block, fixed state)");
}

void ParticleRenderer::draw(GLsizei n) {
  const GLfloat depth_one = 1.0f;
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, framebuffer_.get());
  glClearNamedFramebufferfv(framebuffer_.get(), GL_COLOR, 0, background_);
  glClearNamedFramebufferfv(framebuffer_.get(), GL_DEPTH, 0, &depth_one);
  if (outline_vertices_ > 0) {  // first, so that particles at the same depth (2D) cover it
    glUseProgram(outline_program_.get());
    glBindVertexArray(outline_array_.get());
    glDrawArrays(GL_LINES, 0, outline_vertices_);
  }
  glUseProgram(prepared_program_);
  glBindVertexArray(vertex_array_.get());
  glDrawArrays(GL_POINTS, 0, n);
  glBindVertexArray(0);
  drawn_ = true;
}

void ParticleRenderer::blit_to_default_framebuffer() const {
  // The offscreen image's row 0 is the top; a window's row 0 is its bottom: flipped on the way.
  const auto w = static_cast<GLint>(width_), h = static_cast<GLint>(height_);
  glBlitNamedFramebuffer(framebuffer_.get(), 0, 0, 0, w, h, 0, h, w, 0, GL_COLOR_BUFFER_BIT, GL_NEAREST);
}

Image ParticleRenderer::read_image() const {
  if (!drawn_) throw Error("opengl backend: read_image before any frame was drawn");
  Image image;
  image.width = width_;
  image.height = height_;
  image.rgba.resize(std::size_t{width_} * height_ * 4);
  // Drawn with the upper-left origin: glReadPixels' first row is the image's top row.
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_.get());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, static_cast<GLsizei>(width_), static_cast<GLsizei>(height_), GL_RGBA, GL_UNSIGNED_BYTE,
               image.rgba.data());
  check("glReadPixels (reading the frame back)");
  return image;
}

}  // namespace sph::gl
