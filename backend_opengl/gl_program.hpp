#pragma once
// One compute program from one SPIR-V module: glShaderBinary (GL_SHADER_BINARY_FORMAT_SPIR_V_ARB)
// + glSpecializeShaderARB("main", the pass's specialization constants) + link, each status
// checked, the info log in the error on failure.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "backend_opengl/gl_objects.hpp"
#include "core/backend.hpp"
#include "kernels/kernels.hpp"

namespace sph::gl {

struct CompiledKernel {
  ProgramObject program;
  ModuleDigest digest;  // of the bytes handed to glShaderBinary
};

// Throws sph::Error naming the failing call and the kernel, with the driver's info log.
CompiledKernel compile_compute_program(std::string_view kernel, std::span<const std::uint32_t> spirv,
                                       const std::vector<kernels::SpecConstant>& spec);

// The diagnostic path: the kernel's GLSL (kernels::glsl_source) compiled by the driver's own GLSL
// compiler (glShaderSource + glCompileShader), every specialization constant of `spirv` given as
// #define SPH_SPEC_<id> with the value `spec` specialises it to (common.glsl's SPEC). The digest is
// of the source text handed to GL. With `attributes`, the source also asks for
// GL_EXT_control_flow_attributes (force.comp's [[dont_flatten]] where the driver has it; a driver
// without it warns). Throws sph::Error with the info log on failure.
CompiledKernel compile_compute_source(std::string_view kernel, std::string_view glsl, std::span<const std::uint32_t> spirv,
                                      const std::vector<kernels::SpecConstant>& spec, bool attributes);
// The source compile_compute_source hands to GL (for tests).
std::string specialized_glsl(std::string_view glsl, std::span<const std::uint32_t> spirv,
                             const std::vector<kernels::SpecConstant>& spec, bool attributes);

}  // namespace sph::gl
