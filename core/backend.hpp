#pragma once
// The Backend interface: one simulation on one device. Backends know nothing of benchmarks or
// metrics; they load a validated configuration and initial state, step in timed batches and read
// the state back at sample points.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/live_view.hpp"
#include "core/particle_state.hpp"
#include "core/sim_config.hpp"

namespace sph {

struct DeviceLimits {
  std::uint32_t max_workgroup_size_x = 0;
  std::uint32_t max_workgroup_invocations = 0;
  std::uint32_t max_workgroup_count[3] = {0, 0, 0};
  std::uint64_t max_storage_buffer_bytes = 0;  // largest single storage buffer binding
  std::uint64_t device_memory_bytes = 0;       // device-local memory (0: unknown)
  std::uint32_t max_shared_memory_bytes = 0;
  // Storage buffers one compute shader may declare (OpenGL's GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS,
  // which a driver may count over every declared block, used or not; Vulkan's
  // maxPerStageDescriptorStorageBuffers); 0: no limit known.
  std::uint32_t max_storage_blocks_per_kernel = 0;
};

struct DeviceInfo {
  std::string api;          // "vulkan", "opengl", "cpu"
  std::string api_version;  // e.g. "1.3.230" or "4.5 (Core Profile) Mesa 22.3.6"
  std::string device;       // device name
  std::string driver;       // driver name and version
  bool software = false;    // a CPU implementation (lavapipe, llvmpipe, the reference)
  DeviceLimits limits;
};

// Where a batch's time came from.
enum class TimingSource : std::uint32_t {
  gpu_timestamps = 0,  // GPU timestamp queries around the batch
  wall_clock = 1,      // wall time around submission + finish (driver timers read zero)
  cpu = 2,             // the CPU reference: wall time of the computation itself
};
std::string_view to_string(TimingSource);

struct BatchTiming {
  std::int64_t steps = 0;
  double device_seconds = 0.0;  // time of the batch on the device (see source)
  double cpu_seconds = 0.0;     // host time spent recording and submitting the batch
  double wall_seconds = 0.0;    // host wall time of the whole call, waiting included
  TimingSource source = TimingSource::cpu;
};
// Adds a batch's timing to a running total (steps and seconds; the source is the latest one's).
void accumulate(BatchTiming& total, const BatchTiming& batch);

// The device time of one kind of pass over a profiled run (Backend::profile): passes of the same
// name in a step (the prefix sum's levels) are summed under it.
struct PassTime {
  std::string pass;            // kernels::pass_name: the kernel, or clear_<buffer> for a fill
  double device_seconds = 0.0; // summed over the profiled steps
  std::int64_t executions = 0; // times the pass ran (steps x its count in a step)
};

// A run of steps with a device timestamp before and after every pass. A pass's time runs from
// the moment everything before it had finished to its own end (its launch and execution); the
// gap is the rest of the span (barriers, the device waiting for the host to issue the next
// command, the timestamps themselves). Profiling perturbs what it measures: step() stays the
// measurement, this is the breakdown.
struct PassProfile {
  std::int64_t steps = 0;
  double device_seconds = 0.0;   // the profiled steps' span on the device
  std::vector<PassTime> passes;  // in the order of a step's passes
  TimingSource source = TimingSource::gpu_timestamps;
  // Non-empty: this device gives no per-pass times, and why (the steps still ran).
  std::string unavailable;
  double pass_seconds() const;   // the sum over passes
  double gap_seconds() const { return device_seconds - pass_seconds(); }
};
// Adds a profile of more steps to a running one (passes by name, in first-seen order; once a
// batch was unavailable, the total says so).
void accumulate(PassProfile& total, const PassProfile& batch);

// Execution choices of a backend, for experiments that isolate where time goes (barrier scope,
// memory types, kernel source, submission cadence): key -> value, keys declared by the backend's
// factory (BackendFactory::tuning). Empty: every key at its default, the measured configuration.
using Tuning = std::map<std::string, std::string>;

struct TuningKey {
  std::string name;
  std::string help;
  // The values accepted, the default first. Empty: an integer in [min, max], default `fallback`.
  std::vector<std::string> values;
  std::int64_t min = 0, max = 0, fallback = 0;
  std::string default_value() const;
};

// Checks every key and value of `tuning` against `keys` (InvalidInput naming the key, the
// backend and what it accepts).
void check_tuning(std::string_view backend, const std::vector<TuningKey>& keys, const Tuning& tuning);
// The value of `key` (declared in `keys`) in `tuning`, or its default.
std::string tuning_value(const std::vector<TuningKey>& keys, const Tuning& tuning, std::string_view key);
std::int64_t tuning_number(const std::vector<TuningKey>& keys, const Tuning& tuning, std::string_view key);
// "key=value key=value", in key order ("" when empty).
std::string to_string(const Tuning& tuning);

// A digest of a shader module exactly as handed to the API, so tests can assert that both APIs
// consumed byte-identical SPIR-V.
struct ModuleDigest {
  std::string kernel;
  std::uint64_t fnv1a = 0;
  std::size_t bytes = 0;
  bool operator==(const ModuleDigest&) const = default;
};

// What a driver reports of one pass's compiled pipeline (Vulkan's
// VK_KHR_pipeline_executable_properties: register counts, code size and the like, named as the
// driver names them), so that a pass's time can be read beside its occupancy.
struct PassPipelineStatistics {
  std::string pass;  // the pass's name, as in the per-pass profile
  std::vector<std::pair<std::string, double>> statistics;
};

// The grid's shared-memory stage (SimParams::grid_stage) in the density pass the last read_state
// followed: its work groups that gathered their rows of cells into shared memory, and those whose
// rows did not fit and read the candidates from the sorted buffer instead (both 0 without it).
struct StageGroups {
  std::uint64_t staged = 0;
  std::uint64_t unstaged = 0;
  bool operator==(const StageGroups&) const = default;
};

// An RGBA8 image, rows top to bottom.
struct Image {
  std::uint32_t width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
};

enum class ColorField : std::uint32_t { none = 0, speed = 1, density = 2, pressure = 3 };

// How particles are drawn into the offscreen target (frame mode, render, viewer). The paper's
// look is the default: 1000 x 1000, black 5-pixel points on light grey, the box filling the frame.
struct DrawSettings {
  std::uint32_t width = 1000, height = 1000;
  float point_size = 5.0f;
  float background[4] = {0.92f, 0.92f, 0.92f, 1.0f};
  float color[4] = {0.0f, 0.0f, 0.0f, 1.0f};
  ColorField field = ColorField::none;  // none: `color` for every particle
  float range[2] = {0.0f, 1.0f};        // field value mapped to the colour ramp's ends
  // Column-major clip-from-world transform, OpenGL conventions (y up, z in [-1, 1]); backends
  // adapt it to their API. Default: identity, which maps the paper's box [-1, 1]^2 to the frame.
  float view_projection[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  bool round_points = false;  // discs (sprites) instead of the paper's square points
  bool box_outline = false;   // the simulation box's edges as grey lines (orientation in 3D views)
};

class Backend {
 public:
  virtual ~Backend() = default;
  Backend() = default;
  Backend(const Backend&) = delete;
  Backend& operator=(const Backend&) = delete;

  virtual const DeviceInfo& device() const = 0;
  // Builds and specialises pipelines, allocates and uploads. Throws Unsupported for a
  // configuration this device cannot run (work-group size, memory), InvalidInput for one no
  // device could, or for a tuning key or value this backend does not declare. May be called
  // again with another configuration; the tuning applies to this load only.
  virtual void load(const SimConfig& config, const ParticleState& initial, const Tuning& tuning) = 0;
  void load(const SimConfig& config, const ParticleState& initial) { load(config, initial, Tuning{}); }
  // Runs k steps as one batch, waits for completion and reports its timing. No readback.
  virtual BatchTiming step(int k) = 0;
  // Runs k steps with a timestamp around every pass (PassProfile). Default: the steps run
  // through step() and the profile says that this backend has no per-pass times.
  virtual PassProfile profile(int k);
  virtual ParticleState read_state() = 0;
  // Which neighbour mode actually runs after load (resolves `automatic`).
  virtual NeighborMode active_neighbor_mode() const = 0;
  // Modules consumed by the last load (empty for the CPU reference).
  virtual std::vector<ModuleDigest> module_digests() const { return {}; }
  // The driver's statistics of the last load's pipelines, where the backend was asked for them
  // (Vulkan: the vk_pipeline_stats tuning) and the driver reports them; empty otherwise.
  virtual std::vector<PassPipelineStatistics> pipeline_statistics() const { return {}; }
  // The stage's groups as of the last read_state (StageGroups; zero for the CPU reference).
  virtual StageGroups grid_stage_groups() const { return {}; }
  // Device memory the last load's buffers take: every storage buffer and the parameter block,
  // without guard regions, staging or read-back copies (kernels::Program::device_bytes()). 0
  // before a load and for the CPU reference, whose state lives in host memory.
  virtual std::uint64_t buffer_bytes() const { return 0; }
  // Frame mode (the paper's loop): each frame is one step followed by one draw of the particles,
  // straight from the simulation buffers, into an offscreen colour target; k frames per batch.
  virtual bool can_draw() const { return false; }
  virtual BatchTiming frames(int k, const DrawSettings& draw);
  // Draws the current state into the offscreen target without stepping (the first frame of a
  // sequence, a paused viewer).
  virtual void draw(const DrawSettings& draw);
  // The last frame drawn (RGBA8, rows top to bottom).
  virtual Image read_image();
};

// What a user chooses about a backend (sph --validate / --device, sph-bench alike).
struct BackendOptions {
  // The API's own validation, any message reported through report_backend_message: Vulkan's
  // Khronos validation layer with synchronization validation, OpenGL's KHR_debug output (a debug
  // context, errors and undefined behaviour forwarded).
  bool validate = false;
  std::string device_selector;  // --device: see select_device; empty: the best device
};

// A device as the --device rule sees it: its name, how good a choice it is (lower is better:
// Vulkan ranks discrete, integrated, virtual, CPU; OpenGL hardware before software) and how the
// error message lists it.
struct DeviceCandidate {
  std::string name;
  int rank = 0;
  std::string listed;  // empty: the name
};
// The --device rule every backend follows. `selector` is an index into `devices` (the order
// `sph devices` lists them in), or a case-insensitive substring of a device name, or empty (every
// device matches); among several matches the best ranked wins, the earlier listed breaking ties.
// Throws InvalidInput ("no <api> device matches --device ...", listing the devices) when nothing
// matches, Unsupported when `devices` is empty.
std::size_t select_device(std::string_view api, const std::vector<DeviceCandidate>& devices,
                          std::string_view selector);

// Receives validation/debug messages; installed by tests to fail on any message.
using MessageSink = std::function<void(const std::string& message)>;

struct BackendFactory {
  std::string name;
  std::string description;
  std::function<std::unique_ptr<Backend>(const BackendOptions&)> create;
  // Devices this backend could use here; throws or returns empty when none.
  std::function<std::vector<DeviceInfo>()> enumerate;
  // The tuning keys its load accepts (none: every tuning is refused).
  std::vector<TuningKey> tuning;
  // A window showing this backend's simulation (`sph view`), the backend made with the options;
  // throws Unsupported where no window opens (no display). Empty: this backend draws no window.
  std::function<std::unique_ptr<LiveView>(const BackendOptions&, const ViewSettings&)> open_view;
};

class BackendRegistry {
 public:
  static BackendRegistry& instance();
  void add(BackendFactory factory);
  const std::vector<BackendFactory>& all() const { return factories_; }
  const BackendFactory& find(std::string_view name) const;  // throws InvalidInput
  std::unique_ptr<Backend> create(std::string_view name, const BackendOptions& options = {}) const;

 private:
  std::vector<BackendFactory> factories_;
};

// Static registration from a backend's object library.
struct BackendRegistrar {
  explicit BackendRegistrar(BackendFactory factory) {
    BackendRegistry::instance().add(std::move(factory));
  }
};

// Process-wide sink for backend validation/debug messages (default: print to stderr).
void set_message_sink(MessageSink sink);
void report_backend_message(const std::string& message);

// A stable 64-bit FNV-1a of bytes, for module digests.
std::uint64_t fnv1a64(const void* data, std::size_t bytes);

}  // namespace sph
