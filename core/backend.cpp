#include "core/backend.hpp"

#include <algorithm>
#include <cctype>
#include <iostream>
#include <mutex>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/reference_solver.hpp"

namespace sph {

std::string_view to_string(TimingSource s) {
  switch (s) {
    case TimingSource::gpu_timestamps: return "gpu_timestamps";
    case TimingSource::wall_clock: return "wall_clock_fallback";
    case TimingSource::cpu: return "cpu_wall";
  }
  return "?";
}

BatchTiming Backend::frames(int, const DrawSettings&) {
  throw Unsupported(cat("the ", device().api, " backend cannot draw (no frame mode)"));
}

void Backend::draw(const DrawSettings&) {
  throw Unsupported(cat("the ", device().api, " backend cannot draw"));
}

Image Backend::read_image() {
  throw Unsupported(cat("the ", device().api, " backend cannot draw (no image to read)"));
}

BackendRegistry& BackendRegistry::instance() {
  // The CPU reference is core's own backend and always present; GPU backends add themselves
  // through BackendRegistrar objects in their (whole-archive linked) libraries.
  static BackendRegistry registry = [] {
    BackendRegistry r;
    r.factories_.push_back(BackendFactory{
        "cpu", "double-precision CPU reference solver (OpenMP)",
        [](const BackendOptions& options) -> std::unique_ptr<Backend> {
          auto cpu = std::make_unique<CpuBackend>();
          // One device, index 0; a selector that names no device is refused as by the GPU backends.
          const std::string& selector = options.device_selector;
          std::string name = cpu->device().device, wanted = selector;
          for (auto* s : {&name, &wanted})
            std::transform(s->begin(), s->end(), s->begin(), [](unsigned char c) { return std::tolower(c); });
          if (!selector.empty() && selector != "0" && name.find(wanted) == std::string::npos)
            throw InvalidInput(cat("no cpu device matches --device '", selector,
                                   "' (an index or a name substring); the CPU reference has one: [0] ",
                                   cpu->device().device));
          return cpu;
        },
        [] { return std::vector<DeviceInfo>{CpuBackend().device()}; }});
    return r;
  }();
  return registry;
}

void BackendRegistry::add(BackendFactory factory) {
  factories_.push_back(std::move(factory));
  // A fixed order whatever the link order: cpu, vulkan, opengl, then others by name.
  auto rank = [](const BackendFactory& f) {
    return f.name == "cpu" ? 0 : f.name == "vulkan" ? 1 : f.name == "opengl" ? 2 : 3;
  };
  std::stable_sort(factories_.begin(), factories_.end(), [&](const auto& a, const auto& b) {
    return rank(a) != rank(b) ? rank(a) < rank(b) : a.name < b.name;
  });
}

const BackendFactory& BackendRegistry::find(std::string_view name) const {
  std::string known;
  for (const auto& f : factories_) {
    if (f.name == name) return f;
    known += known.empty() ? "" : ", ";
    known += f.name;
  }
  throw InvalidInput(cat("unknown backend '", name, "' (known: ", known, ")"));
}

std::unique_ptr<Backend> BackendRegistry::create(std::string_view name,
                                                 const BackendOptions& options) const {
  return find(name).create(options);
}

namespace {
std::mutex sink_mutex;
MessageSink& sink() {
  static MessageSink s;
  return s;
}
}  // namespace

void set_message_sink(MessageSink s) {
  std::lock_guard lock(sink_mutex);
  sink() = std::move(s);
}

void report_backend_message(const std::string& message) {
  std::lock_guard lock(sink_mutex);
  if (sink())
    sink()(message);
  else
    std::cerr << message << '\n';
}

std::uint64_t fnv1a64(const void* data, std::size_t bytes) {
  std::uint64_t h = 1469598103934665603ull;
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace sph
