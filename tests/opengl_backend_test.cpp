// OpenGL-specific behaviour: the missing-extension message, the timing label, limits, the KHR_debug
// path (proved live by planted messages), guard bytes, the modules handed to GL, the info log on a
// bad module, and the GLFW window context (run under Xvfb by tests/cli/opengl_cli.cmake). A device
// that really lacks GL_ARB_gl_spirv is the CLI tests' (tests/cli/opengl_cli.cmake: Mesa hides the
// extension there, in a process of its own).
#include <string>

#include <gtest/gtest.h>

#include "backend_opengl/gl_context.hpp"
#include "backend_opengl/gl_debug.hpp"
#include "backend_opengl/gl_device.hpp"
#include "backend_opengl/gl_loader.hpp"
#include "backend_opengl/gl_program.hpp"
#include "backend_opengl/opengl_backend.hpp"
#include "core/error.hpp"
#include "kernels/kernels.hpp"
#include "tests/opengl_test_peer.hpp"
#include "tests/support.hpp"

namespace sph::test {
namespace {

class OpenGLBackendTest : public StrictBackendTest {
 protected:
  void SetUp() override {
    if (!backend_available("opengl")) GTEST_SKIP() << "no OpenGL device here";
  }
  std::unique_ptr<OpenGLBackend> make(BackendOptions options = strict_options()) {
    return std::make_unique<OpenGLBackend>(options);
  }
};

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Unsupported& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no exception";
}

TEST(OpenGLDebugOutput, ErrorsFailAndPerformanceNotesDoNot) {
  EXPECT_TRUE(gl::forwarded(GL_DEBUG_TYPE_ERROR, GL_DEBUG_SEVERITY_LOW));
  EXPECT_TRUE(gl::forwarded(GL_DEBUG_TYPE_UNDEFINED_BEHAVIOR, GL_DEBUG_SEVERITY_NOTIFICATION));
  EXPECT_TRUE(gl::forwarded(GL_DEBUG_TYPE_DEPRECATED_BEHAVIOR, GL_DEBUG_SEVERITY_LOW));
  EXPECT_TRUE(gl::forwarded(GL_DEBUG_TYPE_OTHER, GL_DEBUG_SEVERITY_HIGH));
  EXPECT_TRUE(gl::forwarded(GL_DEBUG_TYPE_PORTABILITY, GL_DEBUG_SEVERITY_MEDIUM));
  // NVIDIA 580: "Buffer performance warning: Buffer object 1 (bound to GL_SHADER_STORAGE_BUFFER
  // ...) is being copied/moved from VIDEO memory to HOST memory" at medium severity.
  EXPECT_FALSE(gl::forwarded(GL_DEBUG_TYPE_PERFORMANCE, GL_DEBUG_SEVERITY_MEDIUM));
  EXPECT_FALSE(gl::forwarded(GL_DEBUG_TYPE_OTHER, GL_DEBUG_SEVERITY_NOTIFICATION));
}

// What the backend's constructor checks of every context: a missing extension is Unsupported,
// naming the device, its version and what it lacks.
TEST(OpenGLFeatures, AMissingExtensionIsAClearError) {
  DeviceInfo d;
  d.device = "Some GPU";
  d.api_version = "4.5 (Core Profile) Some driver";
  gl::Features f;
  f.compute = true;
  EXPECT_EQ(message_of([&] { gl::require_features(f, d); }),
            "OpenGL device 'Some GPU' (4.5 (Core Profile) Some driver) lacks GL_ARB_gl_spirv, which the opengl "
            "backend needs to load its SPIR-V kernels");
  f.gl_spirv = true;
  f.compute = false;
  EXPECT_EQ(message_of([&] { gl::require_features(f, d); }),
            "OpenGL device 'Some GPU' (4.5 (Core Profile) Some driver) has no compute shaders (GL_ARB_compute_shader)");
  f.compute = true;
  EXPECT_EQ(message_of([&] { gl::require_features(f, d); }), "no exception");
}

TEST_F(OpenGLBackendTest, DeviceDescribesGlAndItsLimits) {
  auto gl = make();
  const DeviceInfo& d = gl->device();
  EXPECT_EQ(d.api, "opengl");
  EXPECT_EQ(d.api_version.rfind("4.", 0), 0u) << d.api_version;
  EXPECT_FALSE(d.device.empty());
  EXPECT_GE(d.limits.max_workgroup_size_x, 1024u);  // GL 4.3's minimum
  EXPECT_GE(d.limits.max_workgroup_invocations, 1024u);
  for (auto c : d.limits.max_workgroup_count) EXPECT_GE(c, 65535u);
  EXPECT_GE(d.limits.max_storage_buffer_bytes, 1u << 24);  // 16 MiB minimum
  EXPECT_GE(d.limits.max_shared_memory_bytes, 32768u);
  EXPECT_TRUE(gl->features().debug_context) << "validate asked for a debug context";
  const auto listed = BackendRegistry::instance().find("opengl").enumerate();
  ASSERT_FALSE(listed.empty());
  EXPECT_EQ(listed.front().device, d.device);
}

TEST_F(OpenGLBackendTest, TimingSourceIsLabelled) {
  auto gl = make();
  const Scene s = scene("dam_break", Preset::paper, 256);
  gl->load(s.config, s.initial);
  const BatchTiming t = gl->step(3);
  EXPECT_EQ(t.steps, 3);
  EXPECT_GT(t.device_seconds, 0.0);
  EXPECT_GT(t.cpu_seconds, 0.0);
  EXPECT_LE(t.cpu_seconds, t.wall_seconds);
  if (gl->device().software) {
    // llvmpipe's timestamps are the host clock at submission: the batch is wall-clock timed.
    EXPECT_EQ(t.source, TimingSource::wall_clock);
    EXPECT_DOUBLE_EQ(t.device_seconds, t.wall_seconds);
  } else {
    EXPECT_EQ(t.source, TimingSource::gpu_timestamps);
    EXPECT_LE(t.device_seconds, t.wall_seconds);
  }
  const BatchTiming none = gl->step(0);
  EXPECT_EQ(none.steps, 0);
}

TEST_F(OpenGLBackendTest, WorkgroupSizeOverTheLimitIsUnsupported) {
  auto gl = make();
  const std::uint32_t over = gl->device().limits.max_workgroup_size_x * 2;
  const Scene s = scene("dam_break", Preset::paper, 256, {{"workgroup_size", over}});
  const std::string m = message_of([&] { gl->load(s.config, s.initial); });
  EXPECT_NE(m.find("exceeds this device's limit of " + std::to_string(over / 2)), std::string::npos) << m;
  EXPECT_THROW(gl->step(1), Error) << "a refused load must leave nothing to step";
  // The backend is still usable after a refused load.
  const Scene ok = scene("dam_break", Preset::paper, 256);
  gl->load(ok.config, ok.initial);
  EXPECT_EQ(gl->step(1).steps, 1);
}

TEST_F(OpenGLBackendTest, PlantedDebugMessageReachesTheCollector) {
  auto gl = make();
  OpenGLBackendTestPeer(*gl).plant_debug_message("planted on purpose");
  const auto got = messages_.take();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_NE(got[0].find("planted on purpose"), std::string::npos) << got[0];
  EXPECT_NE(got[0].find("error"), std::string::npos) << got[0];
}

TEST_F(OpenGLBackendTest, DriverErrorReachesTheCollector) {
  auto gl = make();
  OpenGLBackendTestPeer(*gl).plant_gl_error();
  const auto got = messages_.take();
  ASSERT_FALSE(got.empty()) << "an invalid glBindBufferBase produced no KHR_debug message";
  EXPECT_NE(got[0].find("(error"), std::string::npos) << got[0];
}

TEST_F(OpenGLBackendTest, WithoutValidationNothingIsForwarded) {
  BackendOptions o;
  auto gl = make(o);
  OpenGLBackendTestPeer(*gl).plant_gl_error();
  EXPECT_TRUE(messages_.take().empty());
}

TEST_F(OpenGLBackendTest, ModulesHandedToGlAreTheEmbeddedOnes) {
  auto gl = make();
  const Scene s = scene("dam_break", Preset::paper, 256);
  gl->load(s.config, s.initial);
  const auto digests = gl->module_digests();
  ASSERT_EQ(digests.size(), kernels::kKernelCount);
  for (std::uint32_t k = 0; k < kernels::kKernelCount; ++k) {
    const auto kernel = static_cast<kernels::Kernel>(k);
    const auto words = kernels::spirv(kernel);
    EXPECT_EQ(digests[k].kernel, kernels::name(kernel));
    EXPECT_EQ(digests[k].bytes, words.size_bytes());
    EXPECT_EQ(digests[k].fnv1a, fnv1a64(words.data(), words.size_bytes()));
  }
}

TEST_F(OpenGLBackendTest, GuardBytesAreCountedWhenDamaged) {
  auto gl = make();
  OpenGLBackendTestPeer peer(*gl);
  peer.plant_guards(64);
  const Scene s = scene("dam_break", Preset::paper, 999);  // not a multiple of the work-group size
  gl->load(s.config, s.initial);
  gl->step(5);
  EXPECT_EQ(peer.corrupted_guard_bytes(), 0u);
  peer.corrupt_guard();
  EXPECT_EQ(peer.corrupted_guard_bytes(), 4u);
}

TEST_F(OpenGLBackendTest, BadModuleFailsWithTheCallAndTheInfoLog) {
  auto gl = make();  // a current context with entry points loaded
  // A valid module specialised with a constant id it does not declare: the driver must refuse.
  const auto words = kernels::spirv(kernels::Kernel::integrate);
  const std::string m = [&] {
    try {
      gl::compile_compute_program("integrate", words, {{0, 128}, {77, 1}});
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  }();
  EXPECT_NE(m.find("glSpecializeShaderARB"), std::string::npos) << m;
  EXPECT_NE(m.find("integrate"), std::string::npos) << m;
  messages_.take();  // the driver's KHR_debug report of the same failure is expected here
}

// Two backends on the same EGL display, a device probe between their calls, one destroyed
// before the other finishes: each call must find its own context and the display must survive
// (eglTerminate would take every context on the display with it).
TEST_F(OpenGLBackendTest, BackendsShareTheDisplaySafely) {
  const Scene s = scene("dam_break", Preset::paper, 300);
  auto a = make();
  auto b = make();
  a->load(s.config, s.initial);
  b->load(s.config, s.initial);
  a->step(4);
  BackendRegistry::instance().find("opengl").enumerate();  // probes with short-lived contexts
  b->step(4);
  const ParticleState after_a = a->read_state();
  a.reset();
  const ParticleState after_b = b->read_state();
  ASSERT_EQ(after_a.size(), after_b.size());
  for (std::size_t i = 0; i < after_a.size(); ++i) ASSERT_EQ(after_a.position[i], after_b.position[i]) << i;
  b->step(1);
  EXPECT_NE(b->read_state().position[0], after_b.position[0]) << "the surviving backend no longer computes";
}

// A GLFW window context runs the same backend (the viewer's path). Needs a display: without one
// it skips; tests/cli/opengl_cli.cmake runs it under Xvfb where xvfb-run exists.
TEST_F(OpenGLBackendTest, RunsInAGlfwWindowContext) {
  if (std::getenv("DISPLAY") == nullptr) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  const Scene s = scene("dam_break", Preset::paper, 500);
  // glvnd allows one current context per thread across EGL and GLX: the headless run goes first.
  ParticleState b;
  std::vector<ModuleDigest> headless_digests;
  {
    auto headless = make();
    headless->load(s.config, s.initial);
    headless->step(10);
    b = headless->read_state();
    headless_digests = headless->module_digests();
  }
  gl::WindowSettings w;
  w.width = w.height = 64;
  w.visible = false;
  w.debug = true;
  OpenGLBackend window(std::make_unique<gl::GlfwContext>(w), strict_options());
  EXPECT_NE(window.context().platform().find("GLFW"), std::string::npos);
  EXPECT_TRUE(window.features().debug_context);
  window.load(s.config, s.initial);
  window.step(10);
  const ParticleState a = window.read_state();
  ASSERT_EQ(a.size(), b.size());
  double max_dx = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) max_dx = std::max(max_dx, glm::length(a.position[i] - b.position[i]));
  EXPECT_LE(max_dx, 1e-5 * s.config->h);
  EXPECT_EQ(window.module_digests(), headless_digests);
}

}  // namespace
}  // namespace sph::test
