#pragma once
// The Backend on OpenGL 4.5+ with GL_ARB_gl_spirv: the same embedded SPIR-V modules and the same
// program description (kernels/kernels.hpp) as Vulkan, one GL program per pass, immutable SSBOs,
// storage barriers between passes, GL_TIMESTAMP queries around each batch (or a glFinish +
// wall-clock fallback where the driver's timers do not time compute work, labelled as such).
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backend_opengl/gl_context.hpp"
#include "backend_opengl/gl_device.hpp"
#include "backend_opengl/gl_objects.hpp"
#include "backend_opengl/gl_program.hpp"
#include "backend_opengl/gl_renderer.hpp"
#include "core/backend.hpp"
#include "kernels/kernels.hpp"

namespace sph {

namespace gl {
class VulkanMemory;  // gl_vulkan_memory.hpp: gl_memory=vulkan
}

class OpenGLBackend final : public Backend {
 public:
  // Headless: an EGL context on the device options.device_selector names (index or substring of
  // the renderer, as `sph devices` lists them; default: the first, hardware before software).
  explicit OpenGLBackend(const BackendOptions& options);
  // Runs in the given context (a gl::GlfwContext for the viewer, say); the backend makes it
  // current whenever it calls GL. With options.validate the context should be a debug one.
  OpenGLBackend(std::unique_ptr<gl::Context> context, const BackendOptions& options);
  ~OpenGLBackend() override;

  const DeviceInfo& device() const override { return info_; }
  using Backend::load;
  void load(const SimConfig& config, const ParticleState& initial, const Tuning& tuning) override;
  BatchTiming step(int k) override;
  // GL_TIMESTAMP queries before and after every pass (chunks of kProfileChunkSteps steps, each
  // read back before the next); unavailable where the GL timer does not time the device.
  PassProfile profile(int k) override;
  ParticleState read_state() override;
  NeighborMode active_neighbor_mode() const override;
  std::uint64_t buffer_bytes() const override;
  std::vector<ModuleDigest> module_digests() const override { return digests_; }
  StageGroups grid_stage_groups() const override { return stage_groups_; }

  // Drawing (gl_renderer.cpp): the particles straight from the storage buffers, bound as vertex
  // buffers, into an offscreen RGBA8 framebuffer.
  bool can_draw() const override { return true; }
  BatchTiming frames(int k, const DrawSettings& draw) override;
  void draw(const DrawSettings& draw) override;
  Image read_image() override;
  // The viewer (in a gl::GlfwContext): `steps` steps, then one draw into an offscreen target of
  // the given size, blitted to the context's default framebuffer. The caller swaps buffers.
  void draw_to_window(int steps, const DrawSettings& draw, std::uint32_t width, std::uint32_t height);

  gl::Context& context() { return *context_; }
  const gl::Features& features() const { return features_; }

 private:
  // Planted faults, misuses and guard regions for the tests (tests/opengl_test_peer.hpp).
  friend class OpenGLBackendTestPeer;

  // A pass as the step loop replays it.
  struct RecordedPass {
    kernels::PassKind kind = kernels::PassKind::dispatch;
    GLuint program = 0;
    kernels::DispatchSize groups;
    GLbitfield barrier = 0;  // issued after the pass, for what the next pass does
    GLuint fill_buffer = 0;
    GLsizeiptr fill_bytes = 0;
    GLuint fill_restore = 0;  // gl_clear=compute: the storage buffer to bind back at binding 0
  };
  struct StorageBuffer {
    kernels::StorageBuffer layout;
    gl::Buffer buffer;
  };
  // The load's tuning (opengl_tuning_keys), resolved.
  struct Settings {
    bool glsl_source = false;     // gl_source=glsl or glsl_attributes
    bool glsl_attributes = false; // gl_source=glsl_attributes
    bool all_barriers = false;    // gl_barrier=all
    std::string buffer = "storage";  // gl_buffer
    bool direct_readback = false; // gl_readback=direct
    std::int64_t flush_every = 0; // gl_flush: glFlush every N steps of a batch (0: at its end)
    bool compute_clear = false;   // gl_clear=compute
    bool vulkan_memory = false;   // gl_memory=vulkan
    kernels::SpirvForm spirv = kernels::SpirvForm::glslang;  // spirv (gl_source=spirv only)
  };

  void release_program();
  // Issues one step's passes and barriers (the buffers bound).
  void issue_step();
  void issue_pass(const RecordedPass& pass) const;  // the dispatch or clear alone
  // Times a batch of k steps, each issued by `issue` (step() and frames()).
  BatchTiming timed_batch(int k, const std::function<void()>& issue, const std::string& what);
  gl::ParticleRenderer& renderer();
  void prepare_draw(const DrawSettings& draw);  // once per batch
  void issue_draw();                            // per frame: the barrier and the draw
  void build_program(const SimConfig& config, const ParticleState& initial);
  gl::Buffer create_storage(const void* data, std::size_t bytes, const std::string& what) const;
  void bind_buffers();
  // GL_TIMESTAMP queries time the device here (else: glFinish + wall clock, labelled so).
  bool gpu_timer_usable() const;
  // Waits for `done`; raises if the device stops completing milestones for a minute.
  void wait_for_batch(GLsync done, const std::vector<gl::Sync>& milestones, int k);
  // Guard bytes (kernels::fill_guard) after the buffers' ends that changed since the load wrote
  // them (0 without guard regions).
  std::uint64_t corrupted_guard_bytes();

  std::unique_ptr<gl::Context> context_;  // first member: destroyed after every GL object
  // Set by the tests only (tests/opengl_test_peer.hpp): guard regions of this many bytes after
  // every storage buffer (before a load), and a planted hang: the next batch's waits see a
  // device that completes nothing and give up after this long instead of a minute.
  std::uint32_t guard_bytes_ = 0;
  bool always_dedicated_ = false;  // gl_memory=vulkan: a dedicated allocation for every buffer
  std::chrono::nanoseconds hang_next_batch_{0};
  DeviceInfo info_;
  gl::Features features_;

  Settings settings_;
  std::optional<kernels::Program> program_;
  std::vector<std::string> pass_names_;  // kernels::pass_name of each pass (profiles)
  // Compute programs kept across loads (in this backend's context): a pass whose module words
  // (or GLSL source) and specialization constants are an earlier load's reuses its program, as
  // the Vulkan backend reuses pipelines; the driver's compile is most of a small load's time.
  // Emptied when it holds kMaxKeptPrograms.
  struct ProgramKey {
    bool glsl = false, attributes = false;
    std::vector<std::uint32_t> words;  // the module's, compared whole (no hash can collide)
    std::vector<std::uint32_t> spec;   // (id, value) pairs
    auto operator<=>(const ProgramKey&) const = default;
  };
  static constexpr std::size_t kMaxKeptPrograms = 512;
  std::map<ProgramKey, gl::CompiledKernel> programs_;
  gl::ProgramObject clear_program_;  // gl_clear=compute: backend_opengl/clear_words.comp
  std::uint64_t clear_group_cap_ = 65535;  // its most work groups a dispatch (a test lowers it)
  std::vector<ModuleDigest> digests_;
  StageGroups stage_groups_;  // from the last read_state
  std::vector<RecordedPass> passes_;
  // gl_memory=vulkan: the Vulkan instance, device and allocations behind the storage buffers and
  // their GL memory objects. Declared before buffers_, so destroyed after them (release_program
  // keeps that order too): GL buffers, then memory objects, then the Vulkan memory.
  std::unique_ptr<gl::VulkanMemory> vulkan_memory_;
  std::vector<StorageBuffer> buffers_;
  // read_state copies the state buffers here and reads this one: a client read of a storage
  // buffer itself makes NVIDIA's driver move it to host memory ("copied/moved from VIDEO memory
  // to HOST memory"), and every later step then ran on it over PCIe.
  gl::Buffer readback_;
  gl::Buffer params_;
  gl::Query query_begin_, query_end_;
  std::unique_ptr<gl::ParticleRenderer> renderer_;  // created on first draw
  int dimension_ = 2;                               // of the loaded configuration (the box outline)
};

// The OpenGL devices here, each probed with a short-lived headless context, hardware first:
// what `sph devices` lists and what --device indexes.
std::vector<DeviceInfo> enumerate_opengl_devices();

// The tuning keys OpenGLBackend::load accepts (experiments that isolate where time goes).
const std::vector<TuningKey>& opengl_tuning_keys();

// Steps per profiled chunk: 2 GL_TIMESTAMP queries per pass and step, read back after each chunk.
inline constexpr int kProfileChunkSteps = 64;

}  // namespace sph
