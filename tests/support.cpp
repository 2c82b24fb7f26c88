#include "tests/support.hpp"

#include "backend_opengl/opengl_backend.hpp"
#include "backend_vulkan/vulkan_backend.hpp"
#include "core/error.hpp"
#include "tests/opengl_test_peer.hpp"
#include "tests/vulkan_test_peer.hpp"

namespace sph::test {

std::vector<std::string> all_backends() {
  std::vector<std::string> names;
  for (const auto& f : BackendRegistry::instance().all()) names.push_back(f.name);
  return names;
}

std::vector<std::string> api_backends() {
  std::vector<std::string> names;
  for (const auto& f : BackendRegistry::instance().all())
    if (f.name != "cpu") names.push_back(f.name);
  return names;
}

bool backend_available(const std::string& name) {
  try {
    return !BackendRegistry::instance().find(name).enumerate().empty();
  } catch (const std::exception&) {
    return false;
  }
}

BackendOptions strict_options() {
  BackendOptions o;
  o.validate = true;
  return o;
}

void StrictBackendTest::TearDown() {
  for (const auto& m : messages_.take()) ADD_FAILURE() << "backend message: " << m;
}

std::unique_ptr<Backend> make_backend_or_skip(const std::string& name) {
  if (!backend_available(name)) return nullptr;
  return BackendRegistry::instance().create(name, strict_options());
}

void plant_guards(Backend& backend, std::uint32_t bytes) {
  if (auto* vk = dynamic_cast<vulkan::VulkanBackend*>(&backend)) return vulkan::VulkanBackendTestPeer(*vk).plant_guards(bytes);
  if (auto* gl = dynamic_cast<OpenGLBackend*>(&backend)) return OpenGLBackendTestPeer(*gl).plant_guards(bytes);
  throw Error("plant_guards: the " + backend.device().api + " backend has no guard regions");
}

std::uint64_t corrupted_guard_bytes(Backend& backend) {
  if (auto* vk = dynamic_cast<vulkan::VulkanBackend*>(&backend)) return vulkan::VulkanBackendTestPeer(*vk).corrupted_guard_bytes();
  if (auto* gl = dynamic_cast<OpenGLBackend*>(&backend)) return OpenGLBackendTestPeer(*gl).corrupted_guard_bytes();
  throw Error("corrupted_guard_bytes: the " + backend.device().api + " backend has no guard regions");
}

double float_rounded(double v) {
  volatile float f = static_cast<float>(v);
  return f;
}

Scene scene(const std::string& name, Preset preset, std::int64_t particles, const Overrides& o) {
  return build_scene(find_builtin_scene(name), preset, particles, o);
}

}  // namespace sph::test
