// Per-pass profiles and tuning variants, the experiments that explain the Vulkan/OpenGL ratio:
// - a profile names the program's passes in step order, each time is non-negative and their sum
//   lies within the profiled span; where the timer cannot time the device (llvmpipe's GL
//   timer), the profile says so and holds no passes, but the steps still run;
// - profiling changes no result: the same steps through profile() and through step() give
//   bitwise equal states;
// - every tuning value computes the same thing: on the software drivers barriers, memory types,
//   buffer creation, read-back path and submission cadence change nothing they compute, so the
//   states are bitwise equal; the GLSL source compiled by the GL driver itself is within 1e-5 h
//   of the SPIR-V after 100 physical steps;
// - keys and values a backend does not declare are refused.
// Every Vulkan case runs under the validation layer with synchronization validation, every GL
// case with KHR_debug (StrictBackendTest): a variant that broke synchronization would fail.
#include <algorithm>
#include <sstream>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "backend_opengl/gl_program.hpp"
#include "backend_opengl/opengl_backend.hpp"
#include "core/error.hpp"
#include "core/reference_solver.hpp"
#include "core/metrics.hpp"
#include "core/profiled_backend.hpp"
#include "studies/cost.hpp"
#include "kernels/kernels.hpp"
#include "tests/opengl_test_peer.hpp"
#include "tests/support.hpp"

namespace sph::test {
namespace {


// The grid with every pass (clear, count, scan levels, scatter keys, scatter, the three step
// passes), bitwise reproducible so that two runs can be compared exactly.
Scene grid_scene(std::int64_t n = 600) {
  return scene("dam_break", Preset::physical, n, {{"neighbor", "grid"}, {"deterministic", true}});
}

ParticleState run_steps(Backend& b, const Scene& s, int k, const Tuning& tuning = {}, bool profiled = false) {
  b.load(s.config, s.initial, tuning);
  if (profiled)
    (void)b.profile(k);
  else
    (void)b.step(k);
  return b.read_state();
}

class ProfileTest : public StrictBackendTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(ProfileTest, NamesEveryPassInStepOrderAndSumsWithinItsSpan) {
  auto backend = make_backend_or_skip(GetParam());
  if (!backend) GTEST_SKIP() << "no " << GetParam() << " device here";
  const Scene s = grid_scene();
  backend->load(s.config, s.initial);
  constexpr int kSteps = 70;  // more than one profiled chunk on the GPU backends
  const PassProfile p = backend->profile(kSteps);
  EXPECT_EQ(p.steps, kSteps);
  if (!p.unavailable.empty()) {
    // Only a device without a usable timer: llvmpipe runs GL compute on the host.
    EXPECT_EQ(GetParam(), "opengl");
    EXPECT_TRUE(backend->device().software);
    EXPECT_TRUE(p.passes.empty());
    EXPECT_NE(p.unavailable.find("timer"), std::string::npos) << p.unavailable;
    return;
  }
  std::vector<std::string> expected;
  if (GetParam() == "cpu") {
    expected = {"density_pressure", "force", "integrate"};
  } else {
    const kernels::Program program(s.config, backend->device());
    for (const auto& pass : program.step_passes()) {
      const std::string name = kernels::pass_name(pass, program.buffers());
      if (std::find(expected.begin(), expected.end(), name) == expected.end()) expected.push_back(name);
    }
    EXPECT_EQ(expected.front(), "clear_cell_scan");
    EXPECT_EQ(expected.back(), "integrate");
  }
  std::vector<std::string> names;
  for (const auto& t : p.passes) {
    names.push_back(t.pass);
    EXPECT_GE(t.device_seconds, 0.0) << t.pass;
    EXPECT_EQ(t.executions % kSteps, 0) << t.pass << " ran " << t.executions << " times in " << kSteps << " steps";
    EXPECT_GT(t.executions, 0) << t.pass;
  }
  EXPECT_EQ(names, expected);
  EXPECT_GT(p.device_seconds, 0.0);
  EXPECT_GT(p.pass_seconds(), 0.0);
  // Each pass is timed between timestamps inside the span: the passes cannot sum to more than
  // the span (a relative 1e-9 for the timestamps' rounding), and the gap is what is left.
  EXPECT_LE(p.pass_seconds(), p.device_seconds * (1.0 + 1e-9));
  EXPECT_NEAR(p.gap_seconds(), p.device_seconds - p.pass_seconds(), 1e-15);
}

TEST_P(ProfileTest, ProfilingChangesNoResult) {
  auto backend = make_backend_or_skip(GetParam());
  if (!backend) GTEST_SKIP() << "no " << GetParam() << " device here";
  for (const Scene& s : {grid_scene(), scene("dam_break", Preset::paper, 500, {{"neighbor", "brute_tiled"}})}) {
    const ParticleState stepped = run_steps(*backend, s, 12);
    const ParticleState profiled = run_steps(*backend, s, 12, {}, /*profiled=*/true);
    EXPECT_TRUE(bitwise_equal(stepped, profiled)) << to_string(s.config->neighbor_mode) << ": max |dx| "
                                                  << compare_states(s.config, stepped, profiled).max_position_h << " h";
  }
}

INSTANTIATE_TEST_SUITE_P(EveryBackend, ProfileTest, ::testing::Values("cpu", "vulkan", "opengl"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

struct Variant {
  const char* backend;
  Tuning tuning;
};

class TuningTest : public StrictBackendTest, public ::testing::WithParamInterface<Variant> {};

// On the software drivers each variant runs the same computation: bitwise the baseline's state
// (grid, deterministic: every pass; and brute_tiled's shared-memory loop).
TEST_P(TuningTest, ComputesBitwiseTheBaselinesState) {
  const Variant& v = GetParam();
  auto backend = make_backend_or_skip(v.backend);
  if (!backend) GTEST_SKIP() << "no " << v.backend << " device here";
  if (!backend->device().software)
    GTEST_SKIP() << "bitwise equality is a property of the software drivers (a GPU may reorder float sums)";
  for (const Scene& s : {grid_scene(), scene("dam_break", Preset::physical, 500, {{"neighbor", "brute_tiled"}})}) {
    const ParticleState baseline = run_steps(*backend, s, 9);
    const ParticleState variant = run_steps(*backend, s, 9, v.tuning);
    EXPECT_TRUE(bitwise_equal(baseline, variant))
        << to_string(v.tuning) << ", " << to_string(s.config->neighbor_mode) << ": max |dx| "
        << compare_states(s.config, baseline, variant).max_position_h << " h";
  }
}

std::string variant_name(const ::testing::TestParamInfo<Variant>& info) {
  std::string name = info.param.backend;
  for (const auto& [k, v] : info.param.tuning) name += "_" + k + "_" + v;
  return name;
}

INSTANTIATE_TEST_SUITE_P(
    EveryValue, TuningTest,
    ::testing::Values(Variant{"vulkan", {{"vk_barrier", "global"}}}, Variant{"vulkan", {{"vk_memory", "device_host_visible"}}},
                      Variant{"vulkan", {{"vk_memory", "host"}}}, Variant{"vulkan", {{"vk_steps_per_cb", "1"}}},
                      Variant{"vulkan", {{"vk_steps_per_cb", "4"}}}, Variant{"vulkan", {{"vk_robust", "on"}}},
                      Variant{"opengl", {{"gl_barrier", "all"}}},
                      Variant{"opengl", {{"gl_buffer", "storage_dynamic"}}},
                      Variant{"opengl", {{"gl_buffer", "storage_map_read"}}},
                      Variant{"opengl", {{"gl_buffer", "static_draw"}}}, Variant{"opengl", {{"gl_buffer", "dynamic_copy"}}},
                      Variant{"opengl", {{"gl_buffer", "stream_read"}}}, Variant{"opengl", {{"gl_readback", "direct"}}},
                      Variant{"opengl", {{"gl_flush", "1"}}}, Variant{"opengl", {{"gl_clear", "buffer"}}},
                      Variant{"opengl", {{"gl_memory", "vulkan"}}}),
    variant_name);

// gl_clear=compute (the default) clears the grid's buffers with a dispatch instead of
// glClearNamedBufferSubData (gl_clear=buffer): bitwise the same state, also when one work group
// must stride over every word (the dispatch's group count is capped for the large cell buffers of
// big loads) and with the h/2 cells' larger cell buffer in 3D. A clear that missed a word would
// leave stale cell counts behind.
TEST_F(StrictBackendTest, ComputeClearGivesTheBufferClearsStateAlsoWhenItStrides) {
  if (!backend_available("opengl")) GTEST_SKIP() << "no opengl device here";
  auto gl = std::make_unique<OpenGLBackend>(strict_options());
  if (!gl->device().software) GTEST_SKIP() << "bitwise equality is a property of the software drivers";
  Backend* backend = gl.get();
  OpenGLBackend* gl_backend = gl.get();
  const Scene cells_h2 = scene("dam_break_3d", Preset::physical, 600,
                               {{"neighbor", "grid"}, {"deterministic", true}, {"grid_prune", true}, {"grid_cell", 2}});
  for (const Scene& s : {grid_scene(), cells_h2}) {
    const ParticleState baseline = run_steps(*backend, s, 9, {{"gl_clear", "buffer"}});
    for (std::uint64_t cap : {std::uint64_t{65535}, std::uint64_t{1}}) {
      OpenGLBackendTestPeer(*gl_backend).cap_clear_groups(cap);
      const ParticleState cleared = run_steps(*backend, s, 9);
      EXPECT_TRUE(bitwise_equal(baseline, cleared))
          << s.name << ", at most " << cap << " groups: max |dx| " << compare_states(s.config, baseline, cleared).max_position_h;
    }
    OpenGLBackendTestPeer(*gl_backend).cap_clear_groups(65535);
  }
}

// gl_memory=vulkan runs the GL program on storage that Vulkan allocated, exported and GL imported
// (backend_opengl/gl_vulkan_memory.hpp): bitwise the state of the driver's own buffers after 20
// physical steps (2D and 3D grid with every pass, brute and brute_tiled with N not a multiple of
// the work-group size), also with the buffer clears and the direct read-back; every storage
// buffer on an allocation of its own, the guard regions after them intact and their check live on
// that memory; the particles drawn from those buffers the same image. The dedicated allocations
// (GL_DEDICATED_MEMORY_OBJECT_EXT) that a GPU's driver may ask for run too, forced on one case. A copy from the staging
// buffer that missed bytes, or memory GL and Vulkan saw differently, would change the state.
TEST_F(StrictBackendTest, VulkanMemoryGivesTheDriverBuffersStateWithGuardsIntact) {
  if (!backend_available("opengl")) GTEST_SKIP() << "no opengl device here";
  auto gl = std::make_unique<OpenGLBackend>(strict_options());
  if (!gl->device().software) GTEST_SKIP() << "bitwise equality is a property of the software drivers";
  OpenGLBackendTestPeer peer(*gl);
  peer.plant_guards(256);
  const Tuning vulkan{{"gl_memory", "vulkan"}};
  struct Case {
    Scene scene;
    Tuning tuning;
    bool dedicated = false;
  };
  const std::vector<Case> cases = {
      {grid_scene(), vulkan},
      {grid_scene(), vulkan, true},
      {grid_scene(), {{"gl_memory", "vulkan"}, {"gl_clear", "buffer"}}},
      {grid_scene(), {{"gl_memory", "vulkan"}, {"gl_readback", "direct"}}},
      {scene("dam_break_3d", Preset::physical, 600, {{"neighbor", "grid"}, {"deterministic", true}}), vulkan},
      {scene("dam_break", Preset::physical, 499, {{"neighbor", "brute"}}), vulkan},
      {scene("dam_break", Preset::physical, 499, {{"neighbor", "brute_tiled"}}), vulkan},
  };
  for (const Case& c : cases) {
    const std::string what = c.scene.name + " " + std::string(to_string(c.scene.config->neighbor_mode)) + " " +
                             to_string(c.tuning) + (c.dedicated ? " dedicated" : "");
    peer.always_dedicated(c.dedicated);
    const ParticleState baseline = run_steps(*gl, c.scene, 20);
    EXPECT_EQ(peer.vulkan_allocations(), 0u) << what;
    EXPECT_EQ(peer.corrupted_guard_bytes(), 0u) << what;
    const ParticleState variant = run_steps(*gl, c.scene, 20, c.tuning);
    EXPECT_EQ(peer.vulkan_allocations(), peer.storage_buffers()) << what;
    EXPECT_GT(peer.storage_buffers(), 0u) << what;
    if (c.dedicated) {
      EXPECT_EQ(peer.dedicated_vulkan_allocations(), peer.vulkan_allocations()) << what;
    }
    EXPECT_EQ(peer.corrupted_guard_bytes(), 0u) << what;
    EXPECT_TRUE(bitwise_equal(baseline, variant))
        << what << ": max |dx| " << compare_states(c.scene.config, baseline, variant).max_position_h << " h";
    EXPECT_GT(compare_states(c.scene.config, c.scene.initial, variant).max_position_h, 1e-4) << what << ": the fluid moved";
  }
  peer.always_dedicated(false);
  // The guard check reads the imported memory itself: damage planted there is counted.
  peer.corrupt_guard();
  EXPECT_EQ(peer.corrupted_guard_bytes(), 4u);

  // The draw path binds the same buffers as vertex buffers.
  const Scene s = grid_scene();
  DrawSettings draw;
  draw.width = draw.height = 128;
  gl->load(s.config, s.initial);
  gl->step(3);
  gl->draw(draw);
  const Image expected = gl->read_image();
  gl->load(s.config, s.initial, vulkan);
  gl->step(3);
  gl->draw(draw);
  const Image drawn = gl->read_image();
  EXPECT_EQ(drawn.width, expected.width);
  EXPECT_TRUE(drawn.rgba == expected.rgba) << "the image drawn from Vulkan memory differs";
  EXPECT_NE(std::count(expected.rgba.begin(), expected.rgba.end(), std::uint8_t{0}), 0) << "some particle drawn";
}

// gl_memory=vulkan's storage takes no flags or usage hint: the other gl_buffer values are refused
// (one line, InvalidInput) rather than silently ignored, and the backend loads and runs after.
TEST_F(StrictBackendTest, VulkanMemoryRefusesOtherBufferFlags) {
  auto backend = make_backend_or_skip("opengl");
  if (!backend) GTEST_SKIP() << "no opengl device here";
  const Scene s = grid_scene(200);
  for (const char* b : {"storage_dynamic", "storage_map_read", "static_draw", "dynamic_copy", "stream_read"}) {
    try {
      backend->load(s.config, s.initial, {{"gl_memory", "vulkan"}, {"gl_buffer", b}});
      ADD_FAILURE() << b << " was accepted";
    } catch (const InvalidInput& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("gl_memory=vulkan"), std::string::npos) << m;
      EXPECT_NE(m.find(b), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
  }
  backend->load(s.config, s.initial, {{"gl_memory", "vulkan"}, {"gl_buffer", "storage"}});
  EXPECT_EQ(backend->step(2).steps, 2);
}

// The GL driver's own GLSL compiler against its SPIR-V path: the same kernels, so the same
// physics to float rounding (100 physical steps; 2D and 3D, grid and brute_tiled).
TEST_F(StrictBackendTest, GlslSourceFollowsTheSpirvWithin1e5H) {
  auto backend = make_backend_or_skip("opengl");
  if (!backend) GTEST_SKIP() << "no opengl device here";
  // (brute_tiled is small: llvmpipe runs its shared-memory loop slowly.)
  for (const Scene& s : {scene("dam_break", Preset::physical, 800, {{"neighbor", "grid"}}),
                         scene("dam_break", Preset::physical, 250, {{"neighbor", "brute_tiled"}}),
                         scene("dam_break_3d", Preset::physical, 600, {{"neighbor", "grid"}})}) {
    const ParticleState spirv = run_steps(*backend, s, 100);
    const ParticleState glsl = run_steps(*backend, s, 100, {{"gl_source", "glsl"}});
    const StateDeviation d = compare_states(s.config, spirv, glsl);
    EXPECT_LE(d.max_position_h, 1e-5) << s.name << " " << to_string(s.config->neighbor_mode);
    EXPECT_GT(compare_states(s.config, s.initial, glsl).max_position_h, 1e-3) << "the fluid moved";
  }
  // The source handed to GL is the SPIR-V's: a different module digest, the same kernels.
  const Scene s = grid_scene();
  backend->load(s.config, s.initial, {{"gl_source", "glsl"}});
  std::vector<std::string> kernels;
  for (const auto& d : backend->module_digests()) kernels.push_back(d.kernel);
  const kernels::Program program(s.config, backend->device());
  std::vector<std::string> expected;
  for (auto k : program.kernels()) expected.emplace_back(kernels::name(k));
  EXPECT_EQ(kernels, expected);
}

// vk_pipeline_stats=on: where the device reports pipeline statistics, every dispatch pass of the
// profile has its pipeline's, each pass at least one statistic, and the run is bitwise the one
// without them; where it does not (lavapipe), the load is refused in one line naming the
// extension, and the backend loads and runs after. Without the key there are none.
TEST_F(StrictBackendTest, VulkanPipelineStatisticsNameEveryPassOrAreRefusedByName) {
  auto backend = make_backend_or_skip("vulkan");
  if (!backend) GTEST_SKIP() << "no vulkan device here";
  const Scene s = grid_scene(300);
  const ParticleState plain = run_steps(*backend, s, 3);
  EXPECT_TRUE(backend->pipeline_statistics().empty());
  try {
    const ParticleState with = run_steps(*backend, s, 3, {{"vk_pipeline_stats", "on"}});
    EXPECT_TRUE(bitwise_equal(plain, with));
    const PassProfile profile = backend->profile(1);
    std::vector<std::string> dispatched;
    for (const auto& pass : profile.passes)
      if (pass.pass.rfind("clear_", 0) != 0) dispatched.push_back(pass.pass);  // clears are no pipelines
    std::vector<std::string> named;
    for (const PassPipelineStatistics& ps : backend->pipeline_statistics()) {
      named.push_back(ps.pass);
      EXPECT_FALSE(ps.statistics.empty()) << ps.pass;
      for (const auto& [name, value] : ps.statistics) std::printf("[ measured ] %s: %s = %g\n", ps.pass.c_str(), name.c_str(), value);
    }
    EXPECT_EQ(named, dispatched);
  } catch (const Unsupported& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("VK_KHR_pipeline_executable_properties"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    EXPECT_TRUE(bitwise_equal(plain, run_steps(*backend, s, 3)));
  }
}

TEST_F(StrictBackendTest, UndeclaredTuningIsRefused) {
  const Scene s = grid_scene(200);
  for (const std::string name : {"cpu", "vulkan", "opengl"}) {
    auto backend = make_backend_or_skip(name);
    if (!backend) continue;
    EXPECT_THROW(backend->load(s.config, s.initial, {{"no_such_key", "1"}}), InvalidInput) << name;
    if (name == "cpu") continue;
    const std::string enumerated = name == "vulkan" ? "vk_barrier" : "gl_barrier";
    const std::string numeric = name == "vulkan" ? "vk_steps_per_cb" : "gl_flush";
    EXPECT_THROW(backend->load(s.config, s.initial, {{enumerated, "sometimes"}}), InvalidInput) << name;
    if (name == "opengl") {
      for (const char* key : {"gl_clear", "gl_memory", "gl_buffer", "gl_source", "gl_readback"})
        EXPECT_THROW(backend->load(s.config, s.initial, {{key, "sometimes"}}), InvalidInput) << key;
    }
    for (const char* bad : {"-1", "1e3", "", "99999999", "x"})
      EXPECT_THROW(backend->load(s.config, s.initial, {{numeric, bad}}), InvalidInput) << name << " " << bad;
    // The other API's keys are not this one's.
    EXPECT_THROW(backend->load(s.config, s.initial, {{name == "vulkan" ? "gl_source" : "vk_memory", "glsl"}}),
                 InvalidInput);
    // After a refusal the backend still loads and runs.
    backend->load(s.config, s.initial);
    EXPECT_EQ(backend->step(2).steps, 2);
  }
}

// The #defines the GLSL path gives are the constants the module declares, with the values
// specialisation would give (read from the SPIR-V itself: the defaults common.glsl declares).
TEST(GlslSpecialization, DefaultsComeFromTheModuleAndThePassOverridesThem) {
  const auto module = kernels::spirv(kernels::Kernel::grid_scan);
  const auto defaults = kernels::spec_defaults(module);
  auto value_of = [](const std::vector<kernels::SpecConstant>& list, std::uint32_t id) -> long long {
    for (const auto& c : list)
      if (c.id == id) return c.value;
    return -1;
  };
  EXPECT_EQ(value_of(defaults, kernels::kSpecDimension), 2);
  EXPECT_EQ(value_of(defaults, kernels::kSpecScanCount), 1);
  EXPECT_EQ(value_of(defaults, kernels::kSpecScanBlock), 256);
  EXPECT_EQ(value_of(defaults, kernels::kSpecDeterministic), 0);
  EXPECT_EQ(value_of(defaults, kernels::kSpecHasGravity), 1);
  EXPECT_TRUE(std::is_sorted(defaults.begin(), defaults.end(), [](auto& a, auto& b) { return a.id < b.id; }));
  const auto given = kernels::specialized_values(module, {{kernels::kSpecDimension, 3}, {kernels::kSpecScanBlock, 512}, {99, 7}});
  EXPECT_EQ(value_of(given, kernels::kSpecDimension), 3);
  EXPECT_EQ(value_of(given, kernels::kSpecScanBlock), 512);
  EXPECT_EQ(value_of(given, kernels::kSpecScanCount), 1);
  EXPECT_EQ(value_of(given, 99), -1) << "ids the module does not declare are not defined";
  EXPECT_EQ(given.size(), defaults.size());
  const std::string_view glsl = kernels::glsl_source(kernels::Kernel::grid_scan);
  EXPECT_EQ(glsl.substr(0, 13), "#version 450\n");
  EXPECT_EQ(glsl.find("#include"), std::string_view::npos) << "common.glsl is pasted in";
  EXPECT_NE(glsl.find("SPEC(uint, 11, SCAN_BLOCK"), std::string_view::npos);
  const std::string source = gl::specialized_glsl(glsl, module, {{kernels::kSpecScanBlock, 512}}, false);
  EXPECT_EQ(source.rfind("#version 450\n#define SPH_GLSL_SOURCE 1\n", 0), 0u);
  EXPECT_NE(source.find("#define SPH_SPEC_11 512u\n"), std::string::npos);
  EXPECT_NE(source.find("#define SPH_SPEC_1 2u\n"), std::string::npos);
  EXPECT_NE(source.find("#line 2\n"), std::string::npos);
}

// A ProfiledBackend steps through the inner backend's profile(): the same state as plain steps,
// its profile the sum of its batches since the load; the cost study hands each point its table.
TEST_F(StrictBackendTest, ProfiledBackendKeepsTheSumOfItsBatchesAndTheCostStudyReportsIt) {
  const Scene s = grid_scene(300);
  CpuBackend plain;
  ProfiledBackend profiled(std::make_unique<CpuBackend>());
  EXPECT_TRUE(bitwise_equal(run_steps(plain, s, 6), [&] {
    profiled.load(s.config, s.initial);
    (void)profiled.step(2);
    (void)profiled.step(4);
    return profiled.read_state();
  }()));
  EXPECT_EQ(profiled.passes().steps, 6);
  ASSERT_EQ(profiled.passes().passes.size(), 3u);
  for (const auto& p : profiled.passes().passes) EXPECT_EQ(p.executions, 6) << p.pass;
  profiled.load(s.config, s.initial);
  EXPECT_EQ(profiled.passes().steps, 0) << "a load starts a new sum";

  studies::BackendPool pool([](const std::string& name) -> std::unique_ptr<Backend> {
    return std::make_unique<ProfiledBackend>(BackendRegistry::instance().create(name));
  });
  studies::CostSettings c;
  c.backends = {"cpu"};
  c.neighbours = {"grid"};
  c.particles = {200};
  c.cfls = {0.5};
  c.T_end = 0.2;
  c.T_agreement = 0.1;
  c.default_neighbour = "grid";
  c.default_cfl = 0.5;
  c.default_particles = 200;
  std::ostringstream quiet;
  Progress progress(quiet, "sph validate cost");
  const studies::CostStudy study = studies::run_cost_study(c, pool, progress);
  ASSERT_EQ(study.points.size(), 1u);
  const nlohmann::json& passes = study.points[0].passes;
  ASSERT_TRUE(passes.contains("passes")) << passes.dump();
  EXPECT_EQ(passes["steps"].get<std::int64_t>(), study.points[0].steps);
  EXPECT_EQ(passes["passes"].size(), 3u);
  EXPECT_EQ(passes["passes"][0]["pass"], "density_pressure");
  EXPECT_NEAR(passes["device_seconds"].get<double>(), study.points[0].device_seconds, 1e-12)
      << "the point's time is the profiled batches' time";
}

}  // namespace
}  // namespace sph::test
