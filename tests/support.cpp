#include "tests/support.hpp"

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
  o.debug_output = true;
  return o;
}

void StrictBackendTest::TearDown() {
  for (const auto& m : messages_.take()) ADD_FAILURE() << "backend message: " << m;
}

std::unique_ptr<Backend> make_backend_or_skip(const std::string& name) {
  if (!backend_available(name)) return nullptr;
  return BackendRegistry::instance().create(name, strict_options());
}

double float_rounded(double v) {
  volatile float f = static_cast<float>(v);
  return f;
}

Scene scene(const std::string& name, Preset preset, std::int64_t particles, const Overrides& o) {
  return build_scene(find_builtin_scene(name), preset, particles, o);
}

}  // namespace sph::test
