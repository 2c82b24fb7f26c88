#pragma once
// One compute program from one SPIR-V module: glShaderBinary (GL_SHADER_BINARY_FORMAT_SPIR_V_ARB)
// + glSpecializeShaderARB("main", the pass's specialization constants) + link, each status
// checked, the info log in the error on failure.
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "backend_opengl/gl_objects.hpp"
#include "core/backend.hpp"
#include "shaders/kernels.hpp"

namespace sph::gl {

struct CompiledKernel {
  ProgramObject program;
  ModuleDigest digest;  // of the bytes handed to glShaderBinary
};

// Throws sph::Error naming the failing call and the kernel, with the driver's info log.
CompiledKernel compile_compute_program(std::string_view kernel, std::span<const std::uint32_t> spirv,
                                       const std::vector<kernels::SpecConstant>& spec);

}  // namespace sph::gl
