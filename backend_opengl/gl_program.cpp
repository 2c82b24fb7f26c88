#include "backend_opengl/gl_program.hpp"

#include <algorithm>

#include "backend_opengl/gl_error.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::gl {

namespace {

// Info logs are multi-line; errors reach the user as one line.
std::string one_line(std::string log) {
  while (!log.empty() && (log.back() == '\n' || log.back() == '\0' || log.back() == ' ')) log.pop_back();
  for (char& c : log)
    if (c == '\n' || c == '\r') c = ' ';
  return log.empty() ? "(empty info log)" : log;
}

std::string shader_log(GLuint shader) {
  GLint length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  glGetShaderInfoLog(shader, length, nullptr, log.data());
  return one_line(std::move(log));
}

std::string program_log(GLuint program) {
  GLint length = 0;
  glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  glGetProgramInfoLog(program, length, nullptr, log.data());
  return one_line(std::move(log));
}

}  // namespace

namespace {

// Links one compiled compute shader into a program (the shader object is detached afterwards).
ProgramObject link_program(std::string_view kernel, GLuint shader) {
  ProgramObject program(glCreateProgram());
  if (!program) throw Error(cat("glCreateProgram returned 0 for ", kernel));
  glAttachShader(program.get(), shader);
  glLinkProgram(program.get());
  GLint linked = GL_FALSE;
  glGetProgramiv(program.get(), GL_LINK_STATUS, &linked);
  glDetachShader(program.get(), shader);  // the program keeps its code; the shader object can go
  const std::string link_errors = take_errors();
  if (linked != GL_TRUE || !link_errors.empty())
    throw Error(cat("glLinkProgram failed for ", kernel, ": ", link_errors.empty() ? "" : link_errors + "; ",
                    "info log: ", program_log(program.get())));
  return program;
}

}  // namespace

std::string specialized_glsl(std::string_view glsl, std::span<const std::uint32_t> spirv,
                             const std::vector<kernels::SpecConstant>& spec, bool attributes) {
  // The #version line stays first; the definitions follow it, before anything else.
  const std::size_t eol = glsl.find('\n');
  if (glsl.substr(0, 9) != "#version " || eol == std::string_view::npos)
    throw Error("specialized_glsl: the source does not start with a #version line");
  std::string out(glsl.substr(0, eol + 1));
  out += "#define SPH_GLSL_SOURCE 1\n";
  if (attributes) out += "#define SPH_GLSL_ATTRIBUTES 1\n";
  for (const auto& c : kernels::specialized_values(spirv, spec)) out += cat("#define SPH_SPEC_", c.id, ' ', c.value, "u\n");
  out += "#line 2\n";
  out += glsl.substr(eol + 1);
  return out;
}

CompiledKernel compile_compute_source(std::string_view kernel, std::string_view glsl, std::span<const std::uint32_t> spirv,
                                      const std::vector<kernels::SpecConstant>& spec, bool attributes) {
  const std::string source = specialized_glsl(glsl, spirv, spec, attributes);
  CompiledKernel out;
  out.digest = ModuleDigest{std::string(kernel), fnv1a64(source.data(), source.size()), source.size()};
  Shader shader(glCreateShader(GL_COMPUTE_SHADER));
  check(cat("glCreateShader(GL_COMPUTE_SHADER) for ", kernel));
  if (!shader) throw Error(cat("glCreateShader(GL_COMPUTE_SHADER) returned 0 for ", kernel));
  const char* text = source.c_str();
  const auto length = static_cast<GLint>(source.size());
  glShaderSource(shader.get(), 1, &text, &length);
  glCompileShader(shader.get());
  const std::string errors = take_errors();
  GLint compiled = GL_FALSE;
  glGetShaderiv(shader.get(), GL_COMPILE_STATUS, &compiled);
  if (compiled != GL_TRUE || !errors.empty())
    throw Error(cat("glCompileShader (GLSL source) failed for ", kernel, ": ", errors.empty() ? "" : errors + "; ",
                    "info log: ", shader_log(shader.get())));
  out.program = link_program(kernel, shader.get());
  return out;
}

CompiledKernel compile_compute_program(std::string_view kernel, std::span<const std::uint32_t> spirv,
                                       const std::vector<kernels::SpecConstant>& spec) {
  const auto bytes = static_cast<GLsizei>(spirv.size_bytes());
  CompiledKernel out;
  out.digest = ModuleDigest{std::string(kernel), fnv1a64(spirv.data(), spirv.size_bytes()), spirv.size_bytes()};

  Shader shader(glCreateShader(GL_COMPUTE_SHADER));
  check(cat("glCreateShader(GL_COMPUTE_SHADER) for ", kernel));
  if (!shader) throw Error(cat("glCreateShader(GL_COMPUTE_SHADER) returned 0 for ", kernel));
  const GLuint name = shader.get();
  glShaderBinary(1, &name, GL_SHADER_BINARY_FORMAT_SPIR_V_ARB, spirv.data(), bytes);
  check(cat("glShaderBinary(GL_SHADER_BINARY_FORMAT_SPIR_V_ARB, ", bytes, " bytes) for ", kernel));

  std::vector<GLuint> ids, values;
  for (const auto& c : spec) {
    ids.push_back(c.id);
    values.push_back(c.value);
  }
  glSpecializeShaderARB(name, "main", static_cast<GLuint>(ids.size()), ids.data(), values.data());
  const std::string errors = take_errors();
  GLint compiled = GL_FALSE;
  glGetShaderiv(name, GL_COMPILE_STATUS, &compiled);
  if (compiled != GL_TRUE || !errors.empty())
    throw Error(cat("glSpecializeShaderARB(\"main\", ", ids.size(), " constants) failed for ", kernel, ": ",
                    errors.empty() ? "" : errors + "; ", "info log: ", shader_log(name)));

  out.program = link_program(kernel, name);
  return out;
}

}  // namespace sph::gl
