// The `spirv` tuning's three forms of every kernel (kernels.hpp, SpirvForm): glslang's module and
// spirv-opt -O's, both embedded at build time (kernels/spirv.cmake), and the specialized module,
// made at load with the SPIRV-Tools optimizer library and validated in process.
#include <algorithm>
#include <unordered_map>

#include <spirv-tools/libspirv.hpp>
#include <spirv-tools/optimizer.hpp>

#include "core/error.hpp"
#include "core/format.hpp"
#include "kernels/kernels.hpp"

namespace sph::kernels {

namespace embedded {
extern const std::uint32_t density_pressure_optimized[];
extern const std::size_t density_pressure_optimized_words;
extern const std::uint32_t force_optimized[];
extern const std::size_t force_optimized_words;
extern const std::uint32_t integrate_optimized[];
extern const std::size_t integrate_optimized_words;
extern const std::uint32_t grid_count_optimized[];
extern const std::size_t grid_count_optimized_words;
extern const std::uint32_t grid_scan_optimized[];
extern const std::size_t grid_scan_optimized_words;
extern const std::uint32_t grid_scan_add_optimized[];
extern const std::size_t grid_scan_add_optimized_words;
extern const std::uint32_t grid_scatter_keys_optimized[];
extern const std::size_t grid_scatter_keys_optimized_words;
extern const std::uint32_t grid_scatter_optimized[];
extern const std::size_t grid_scatter_optimized_words;
extern const std::uint32_t density_gradient_optimized[];
extern const std::size_t density_gradient_optimized_words;
extern const std::uint32_t density_continuity_optimized[];
extern const std::size_t density_continuity_optimized_words;
}  // namespace embedded

std::string_view to_string(SpirvForm form) {
  switch (form) {
    case SpirvForm::glslang: return "glslang";
    case SpirvForm::optimized: return "optimized";
    case SpirvForm::specialized: return "specialized";
  }
  return "?";
}

std::string_view to_string(SpirvTarget target) {
  return target == SpirvTarget::vulkan1_0 ? "vulkan1.0" : "opengl4.5";
}

TuningKey spirv_tuning_key() {
  return {"spirv",
          "the kernels' SPIR-V: glslang's modules with the modes as specialization constants (the comparison's "
          "definition), the same after spirv-opt -O at build time (constants kept), or at load each pass's module "
          "with its constants frozen to this load's values and the same passes run, handed to the API with no "
          "constants (the specialization a GLSL compiler gets from #defines)",
          {"glslang", "optimized", "specialized"}};
}

SpirvForm spirv_form(const std::vector<TuningKey>& keys, const Tuning& tuning) {
  const std::string value = tuning_value(keys, tuning, "spirv");
  if (value == "optimized") return SpirvForm::optimized;
  if (value == "specialized") return SpirvForm::specialized;
  return SpirvForm::glslang;  // check_tuning has refused anything undeclared
}

std::span<const std::uint32_t> spirv(Kernel k, SpirvForm form) {
  if (form == SpirvForm::glslang) return spirv(k);
  if (form == SpirvForm::specialized)
    throw Error(cat("spirv(", name(k), ", specialized): a specialized module is made per pass (specialize_module)"));
  switch (k) {
    case Kernel::density_pressure:
      return {embedded::density_pressure_optimized, embedded::density_pressure_optimized_words};
    case Kernel::force: return {embedded::force_optimized, embedded::force_optimized_words};
    case Kernel::integrate: return {embedded::integrate_optimized, embedded::integrate_optimized_words};
    case Kernel::grid_count: return {embedded::grid_count_optimized, embedded::grid_count_optimized_words};
    case Kernel::grid_scan: return {embedded::grid_scan_optimized, embedded::grid_scan_optimized_words};
    case Kernel::grid_scan_add: return {embedded::grid_scan_add_optimized, embedded::grid_scan_add_optimized_words};
    case Kernel::grid_scatter_keys:
      return {embedded::grid_scatter_keys_optimized, embedded::grid_scatter_keys_optimized_words};
    case Kernel::grid_scatter: return {embedded::grid_scatter_optimized, embedded::grid_scatter_optimized_words};
    case Kernel::density_gradient:
      return {embedded::density_gradient_optimized, embedded::density_gradient_optimized_words};
    case Kernel::density_continuity:
      return {embedded::density_continuity_optimized, embedded::density_continuity_optimized_words};
  }
  return {};
}

namespace {

// SPIRV-Tools reports through a callback; the first error-level message is kept (later ones
// usually follow from it), on one line.
struct FirstMessage {
  std::string text;
  spvtools::MessageConsumer consumer() {
    return [this](spv_message_level_t level, const char*, const spv_position_t&, const char* message) {
      if (level > SPV_MSG_ERROR || !text.empty() || message == nullptr) return;
      text = message;
      std::replace(text.begin(), text.end(), '\n', ' ');
      while (!text.empty() && text.back() == ' ') text.pop_back();
    };
  }
};

spv_target_env env_of(SpirvTarget target) {
  return target == SpirvTarget::vulkan1_0 ? SPV_ENV_VULKAN_1_0 : SPV_ENV_OPENGL_4_5;
}

}  // namespace

std::string validate_module(std::span<const std::uint32_t> module, SpirvTarget target) {
  spvtools::SpirvTools tools(env_of(target));
  FirstMessage first;
  tools.SetMessageConsumer(first.consumer());
  if (tools.Validate(module.data(), module.size())) return {};
  return first.text.empty() ? std::string("invalid (no message)") : first.text;
}

std::vector<std::uint32_t> specialize_module(std::string_view kernel, std::span<const std::uint32_t> module,
                                             const std::vector<SpecConstant>& spec, SpirvTarget target) {
  // Every constant the module declares, at the value this load gives it, as its new default; the
  // freeze turns those into plain constants, the fold the constant expressions built on them
  // (gl_WorkGroupSize, array sizes, the modes' comparisons), and the performance passes then see
  // constants where there were specialization constants: branches fold, dead code goes.
  std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> defaults;
  for (const SpecConstant& c : specialized_values(module, spec)) defaults[c.id] = {c.value};
  // The universal environment, as the build-time spirv-opt -O (kernels/spirv.cmake): one set of
  // words for both APIs.
  spvtools::Optimizer optimizer(SPV_ENV_UNIVERSAL_1_0);
  FirstMessage first;
  optimizer.SetMessageConsumer(first.consumer());
  optimizer.RegisterPass(spvtools::CreateSetSpecConstantDefaultValuePass(defaults))
      .RegisterPass(spvtools::CreateFreezeSpecConstantValuePass())
      .RegisterPass(spvtools::CreateFoldSpecConstantOpAndCompositePass())
      .RegisterPerformancePasses();
  std::vector<std::uint32_t> out;
  if (!optimizer.Run(module.data(), module.size(), &out))
    throw Error(cat("spirv=specialized: the SPIR-V optimizer failed on the ", kernel, " module: ",
                    first.text.empty() ? std::string("no message") : first.text));
  // The API is handed no constants with this module, so none may be left to default silently.
  if (const std::size_t left = spec_defaults(out).size(); left != 0)
    throw Error(cat("spirv=specialized: the specialized ", kernel, " module still declares ", left,
                    " specialization constants"));
  if (const std::string invalid = validate_module(out, target); !invalid.empty())
    throw Error(cat("spirv=specialized: the specialized ", kernel, " module fails SPIR-V validation for ",
                    to_string(target), ": ", invalid));
  return out;
}

PassModules::Module PassModules::module(const Pass& pass) {
  if (form_ == SpirvForm::glslang) return {spirv(pass.kernel), pass.spec};  // exactly what a load always handed over
  if (form_ == SpirvForm::optimized) {
    // spirv-opt -O drops the constants a module does not use, and GL refuses an id its module
    // lacks (glSpecializeShader: GL_INVALID_VALUE), so only the module's own are handed over.
    const std::span<const std::uint32_t> words = spirv(pass.kernel, form_);
    const std::vector<SpecConstant> declared = spec_defaults(words);
    std::vector<SpecConstant> spec;
    for (const SpecConstant& c : pass.spec)
      if (std::any_of(declared.begin(), declared.end(), [&](const SpecConstant& d) { return d.id == c.id; }))
        spec.push_back(c);
    return {words, spec};
  }
  const std::span<const std::uint32_t> source = spirv(pass.kernel);
  std::vector<SpecConstant> values = specialized_values(source, pass.spec);
  const auto same = [&](const SpecConstant& a, const SpecConstant& b) { return a.id == b.id && a.value == b.value; };
  for (const auto& m : made_)
    if (m->kernel == pass.kernel && std::equal(m->values.begin(), m->values.end(), values.begin(), values.end(), same))
      return {m->words, {}};
  auto made = std::make_unique<Made>(
      Made{pass.kernel, values, specialize_module(name(pass.kernel), source, pass.spec, target_)});
  made_.push_back(std::move(made));
  return {made_.back()->words, {}};
}

}  // namespace sph::kernels
