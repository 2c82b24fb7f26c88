#include "core/backend.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <string>
#include <iostream>
#include <mutex>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/json_input.hpp"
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

void accumulate(BatchTiming& total, const BatchTiming& batch) {
  total.steps += batch.steps;
  total.device_seconds += batch.device_seconds;
  total.cpu_seconds += batch.cpu_seconds;
  total.wall_seconds += batch.wall_seconds;
  total.source = batch.source;
}

double PassProfile::pass_seconds() const {
  double sum = 0.0;
  for (const auto& p : passes) sum += p.device_seconds;
  return sum;
}

void accumulate(PassProfile& total, const PassProfile& batch) {
  total.steps += batch.steps;
  total.device_seconds += batch.device_seconds;
  total.source = batch.source;
  if (!batch.unavailable.empty()) {
    total.unavailable = batch.unavailable;
    total.passes.clear();
  }
  if (!total.unavailable.empty()) return;
  for (const auto& p : batch.passes) {
    auto it = std::find_if(total.passes.begin(), total.passes.end(), [&](const PassTime& t) { return t.pass == p.pass; });
    if (it == total.passes.end()) it = total.passes.insert(total.passes.end(), PassTime{p.pass, 0.0, 0});
    it->device_seconds += p.device_seconds;
    it->executions += p.executions;
  }
}

PassProfile Backend::profile(int k) {
  const BatchTiming t = step(k);
  PassProfile p;
  p.steps = t.steps;
  p.device_seconds = t.device_seconds;
  p.source = t.source;
  p.unavailable = cat("the ", device().api, " backend has no per-pass timestamps");
  return p;
}

std::string TuningKey::default_value() const { return values.empty() ? std::to_string(fallback) : values.front(); }

namespace {

const TuningKey* find_key(const std::vector<TuningKey>& keys, std::string_view name) {
  for (const auto& k : keys)
    if (k.name == name) return &k;
  return nullptr;
}

std::string accepted(const TuningKey& k) {
  if (k.values.empty()) return cat("an integer from ", k.min, " to ", k.max);
  std::string list;
  for (const auto& v : k.values) list += (list.empty() ? "" : ", ") + v;
  return "one of " + list;
}

}  // namespace

void check_tuning(std::string_view backend, const std::vector<TuningKey>& keys, const Tuning& tuning) {
  for (const auto& [name, value] : tuning) {
    const TuningKey* k = find_key(keys, name);
    if (k == nullptr) {
      std::string known;
      for (const auto& key : keys) known += (known.empty() ? "" : ", ") + key.name;
      throw InvalidInput(cat("the ", backend, " backend has no tuning key '", text_excerpt(name), "' (",
                             known.empty() ? std::string("it has none") : "its keys: " + known, ")"));
    }
    bool ok = false;
    if (k->values.empty()) {
      std::int64_t n = 0;
      const char* end = value.data() + value.size();
      const auto r = std::from_chars(value.data(), end, n);
      ok = !value.empty() && r.ec == std::errc{} && r.ptr == end && n >= k->min && n <= k->max;
    } else {
      ok = std::find(k->values.begin(), k->values.end(), value) != k->values.end();
    }
    if (!ok)
      throw InvalidInput(cat("tuning key '", name, "' of the ", backend, " backend: '", text_excerpt(value), "' is not ",
                             accepted(*k)));
  }
}

std::string tuning_value(const std::vector<TuningKey>& keys, const Tuning& tuning, std::string_view key) {
  if (const auto it = tuning.find(std::string(key)); it != tuning.end()) return it->second;
  const TuningKey* k = find_key(keys, key);
  if (k == nullptr) throw Error(cat("tuning_value: '", key, "' is not a declared tuning key"));
  return k->default_value();
}

std::int64_t tuning_number(const std::vector<TuningKey>& keys, const Tuning& tuning, std::string_view key) {
  return std::stoll(tuning_value(keys, tuning, key));  // checked by check_tuning
}

std::string to_string(const Tuning& tuning) {
  std::string out;
  for (const auto& [k, v] : tuning) out += (out.empty() ? "" : " ") + k + "=" + v;
  return out;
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
          (void)select_device("cpu", {{cpu->device().device, 0, {}}}, options.device_selector);
          return cpu;
        },
        [] { return std::vector<DeviceInfo>{CpuBackend().device()}; },
        {},
        {}});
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

std::size_t select_device(std::string_view api, const std::vector<DeviceCandidate>& devices,
                          std::string_view selector) {
  if (devices.empty()) throw Unsupported(cat("no ", api, " device"));
  auto listing = [&] {
    std::string s;
    for (std::size_t i = 0; i < devices.size(); ++i)
      s += cat(i ? ", " : "", '[', i, "] ", devices[i].listed.empty() ? devices[i].name : devices[i].listed);
    return s;
  };
  if (!selector.empty() && std::all_of(selector.begin(), selector.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    std::size_t index = 0;  // saturating: a long run of digits is just a large index
    for (char c : selector) index = std::min<std::size_t>(index * 10 + static_cast<std::size_t>(c - '0'), 1u << 20);
    if (index >= devices.size())
      throw InvalidInput(cat("no ", api, " device matches --device '", selector,
                             "': there is no device with that index; this machine has ", listing()));
    return index;
  }
  const std::string wanted = lower(selector);
  std::size_t best = devices.size();
  for (std::size_t i = 0; i < devices.size(); ++i) {
    if (lower(devices[i].name).find(wanted) == std::string::npos) continue;
    if (best == devices.size() || devices[i].rank < devices[best].rank) best = i;
  }
  if (best == devices.size())
    throw InvalidInput(cat("no ", api, " device matches --device '", selector,
                           "' (an index or a name substring); this machine has ", listing()));
  return best;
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
