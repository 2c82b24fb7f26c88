// The Vulkan backend's own guarantees: validation is live and clean, misuse and bad requests give
// clear errors, batches are timed by GPU timestamps, the modules are the embedded SPIR-V, and the
// re-used command buffers and guard regions do what they claim.
#include <algorithm>
#include <cctype>
#include <string>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "backend_vulkan/vulkan_backend.hpp"
#include "tests/vulkan_test_peer.hpp"
#include "core/error.hpp"
#include "core/metrics.hpp"
#include "kernels/kernels.hpp"
#include "tests/support.hpp"

namespace sph::test {
namespace {

class VulkanBackendTest : public StrictBackendTest {
 protected:
  void SetUp() override {
    if (!backend_available("vulkan")) GTEST_SKIP() << "no Vulkan device on this machine";
  }
  static std::unique_ptr<vulkan::VulkanBackend> make(BackendOptions options = strict_options()) {
    return std::make_unique<vulkan::VulkanBackend>(options);
  }
};

bool same_state(const ParticleState& a, const ParticleState& b) {
  return a.position == b.position && a.velocity == b.velocity && a.density == b.density && a.pressure == b.pressure;
}

TEST_F(VulkanBackendTest, ValidationLayerReportsNothingOnANormalRun) {
  auto backend = make();
  const Scene s = scene("dam_break", Preset::paper, 500);
  backend->load(s.config, s.initial);
  backend->step(3);
  (void)backend->read_state();
  const Scene tiled = scene("dam_break_3d", Preset::physical, 300, {{"neighbor", "brute_tiled"}});
  backend->load(tiled.config, tiled.initial);  // a reload releases the first load's objects
  backend->step(2);
  (void)backend->read_state();
  // TearDown fails the test on any message.
}

// A planted misuse (no barriers between the passes) must be reported by synchronization
// validation, and the message must fail a StrictBackendTest: proof that the clean runs above are
// clean because the layer found nothing, not because it was not listening.
TEST_F(VulkanBackendTest, MissingBarrierIsReportedAndFailsTheTest) {
  auto backend = make();
  vulkan::VulkanBackendTestPeer(*backend).skip_barriers();
  const Scene s = scene("dam_break", Preset::paper, 256);
  backend->load(s.config, s.initial);
  backend->step(2);
  // Run the fixture's own check with its failures intercepted: each message must become one.
  ::testing::TestPartResultArray failures;
  {
    ::testing::ScopedFakeTestPartResultReporter intercept(
        ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &failures);
    StrictBackendTest::TearDown();
  }
  ASSERT_GT(failures.size(), 0) << "synchronization validation reported nothing for a missing barrier";
  bool read_after_write = false;
  for (int i = 0; i < failures.size(); ++i) {
    EXPECT_TRUE(failures.GetTestPartResult(i).nonfatally_failed());
    const std::string message = failures.GetTestPartResult(i).message();
    EXPECT_NE(message.find("SYNC-HAZARD"), std::string::npos) << message;
    read_after_write |= message.find("SYNC-HAZARD-READ-AFTER-WRITE") != std::string::npos;
  }
  EXPECT_TRUE(read_after_write) << "the density -> force dependency without a barrier was not reported";
}

TEST_F(VulkanBackendTest, WorkgroupSizesThatAreNotPowersOfTwoAreRejected) {
  for (const auto& [wg, why] : {std::pair<int, const char*>{0, "must be a positive integer (got 0)"},
                                 {7, "must be a power of two (got 7)"}}) {
    try {
      (void)scene("dam_break", Preset::paper, 100, {{"workgroup_size", wg}});
      ADD_FAILURE() << "work-group size " << wg << " was accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  }
}

TEST_F(VulkanBackendTest, WorkgroupSizeOverTheDeviceLimitIsUnsupported) {
  auto backend = make();
  const std::uint32_t limit = backend->device().limits.max_workgroup_size_x;
  ASSERT_GT(limit, 0u);
  std::uint32_t wg = 1;
  while (wg <= limit) wg *= 2;
  const Scene s = scene("dam_break", Preset::paper, 100, {{"workgroup_size", wg}});
  try {
    backend->load(s.config, s.initial);
    ADD_FAILURE() << "work-group size " << wg << " was accepted";
  } catch (const Unsupported& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("work-group size " + std::to_string(wg)), std::string::npos) << what;
    EXPECT_NE(what.find(std::to_string(limit)), std::string::npos) << what;
    EXPECT_NE(what.find("maxComputeWorkGroup"), std::string::npos) << what;
  }
}

TEST_F(VulkanBackendTest, DeviceSelectorThatMatchesNothingListsTheDevices) {
  const auto devices = BackendRegistry::instance().find("vulkan").enumerate();
  ASSERT_FALSE(devices.empty());
  for (const char* selector : {"no-such-gpu", "99"}) {
    BackendOptions options = strict_options();
    options.device_selector = selector;
    try {
      make(options);
      ADD_FAILURE() << "selector '" << selector << "' matched a device";
    } catch (const InvalidInput& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(selector), std::string::npos) << what;
      EXPECT_NE(what.find(devices[0].device), std::string::npos) << "the message lists no device: " << what;
    }
  }
  // The same device by index and by a (case-insensitive) piece of its name.
  BackendOptions by_index = strict_options();
  by_index.device_selector = "0";
  EXPECT_EQ(make(by_index)->device().device, devices[0].device);
  BackendOptions by_name = strict_options();
  by_name.device_selector = devices[0].device.substr(0, 4);
  for (char& c : by_name.device_selector) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  EXPECT_NE(make(by_name)->device().device.find(devices[0].device.substr(0, 4)), std::string::npos);
}

TEST_F(VulkanBackendTest, DeviceDescriptionCarriesLimitsAndDriver) {
  const auto devices = BackendRegistry::instance().find("vulkan").enumerate();
  ASSERT_FALSE(devices.empty());
  for (const DeviceInfo& d : devices) {
    EXPECT_EQ(d.api, "vulkan");
    EXPECT_FALSE(d.driver.empty());
    EXPECT_GE(d.limits.max_workgroup_size_x, 128u);  // the Vulkan minimum
    EXPECT_GE(d.limits.max_workgroup_invocations, 128u);
    EXPECT_GE(d.limits.max_workgroup_count[0], 65535u);
    EXPECT_GE(d.limits.max_storage_buffer_bytes, std::uint64_t{1} << 27);
    EXPECT_GT(d.limits.device_memory_bytes, 0u);
    EXPECT_GE(d.limits.max_shared_memory_bytes, 16384u);
  }
}

TEST_F(VulkanBackendTest, BatchesAreTimedByGpuTimestamps) {
  auto backend = make();
  ASSERT_TRUE(backend->has_timestamps()) << "lavapipe and every GPU here expose timestampValidBits";
  const Scene s = scene("dam_break", Preset::paper, 1000);
  backend->load(s.config, s.initial);
  // Not timed: the first batch also pays what a driver defers to the first dispatch (lavapipe
  // compiles a pipeline then, inside the timestamps; under the sanitizers on a loaded machine that
  // took longer than twenty steps).
  backend->step(1);
  const BatchTiming one = backend->step(1);
  const BatchTiming many = backend->step(20);
  for (const BatchTiming& t : {one, many}) {
    EXPECT_EQ(t.source, TimingSource::gpu_timestamps);
    EXPECT_GT(t.device_seconds, 0.0);
    EXPECT_GT(t.cpu_seconds, 0.0);
    EXPECT_GE(t.wall_seconds, t.cpu_seconds);
  }
  EXPECT_EQ(many.steps, 20);
  // The timestamps measure the work: twenty steps take clearly longer than one.
  EXPECT_GT(many.device_seconds, 5.0 * one.device_seconds);
}

// Without usable timestamps a batch is timed by the wall clock around submit + finish, and says so.
TEST_F(VulkanBackendTest, WallClockFallbackIsLabelled) {
  auto backend = make();
  vulkan::VulkanBackendTestPeer(*backend).pretend_no_timestamps();
  const Scene s = scene("dam_break", Preset::paper, 500);
  backend->load(s.config, s.initial);
  const BatchTiming t = backend->step(5);
  EXPECT_EQ(t.source, TimingSource::wall_clock);
  EXPECT_GT(t.device_seconds, 0.0);
  EXPECT_LE(t.device_seconds, t.wall_seconds);
}

// Beyond maxComputeWorkGroupCount[0] groups a pass is dispatched as a 2D grid and the kernels
// rebuild the particle index from gl_NumWorkGroups: the state must not change by a bit.
TEST_F(VulkanBackendTest, TwoDimensionalGridOfGroupsGivesTheSameState) {
  for (const char* mode : {"brute", "brute_tiled"}) {
    // 63 groups of 16; a pretended limit of 8 per row makes an 8 x 8 grid (one idle group).
    const Scene s = scene("dam_break", Preset::paper, 1000, {{"neighbor", mode}, {"workgroup_size", 16}});
    auto row = make();
    row->load(s.config, s.initial);
    row->step(10);
    auto grid = make();
    vulkan::VulkanBackendTestPeer(*grid).pretend_max_workgroup_count(8);
    grid->load(s.config, s.initial);
    grid->step(10);
    EXPECT_TRUE(same_state(row->read_state(), grid->read_state())) << mode;
  }
}

TEST_F(VulkanBackendTest, ModuleDigestsAreThoseOfTheEmbeddedSpirv) {
  auto backend = make();
  EXPECT_TRUE(backend->module_digests().empty());
  const Scene s = scene("dam_break", Preset::paper, 100);
  backend->load(s.config, s.initial);
  const auto digests = backend->module_digests();
  ASSERT_EQ(digests.size(), kernels::kKernelCount);
  for (kernels::Kernel k : {kernels::Kernel::density_pressure, kernels::Kernel::force, kernels::Kernel::integrate}) {
    const auto words = kernels::spirv(k);
    const ModuleDigest expected{std::string(kernels::name(k)), fnv1a64(words.data(), words.size_bytes()),
                                words.size_bytes()};
    EXPECT_NE(std::find(digests.begin(), digests.end(), expected), digests.end()) << kernels::name(k);
  }
}

TEST_F(VulkanBackendTest, ReadBackAfterLoadReturnsTheInitialState) {
  auto backend = make();
  const Scene s = scene("dam_break_3d", Preset::physical, 500);
  backend->load(s.config, s.initial);
  const ParticleState back = backend->read_state();
  ASSERT_EQ(back.size(), s.initial.size());
  const StateDeviation d = compare_states(s.config, back, s.initial);
  EXPECT_LE(d.max_position_h, 1e-6);  // float rounding of the positions only
  EXPECT_EQ(back.dimension, 3);
}

// Batches are cut into re-used command buffers of at most kMaxStepsPerCommandBuffer steps; how a
// run is cut into batches must not change a single bit of the result.
TEST_F(VulkanBackendTest, BatchSplittingAndCommandBufferReuseDoNotChangeTheResult) {
  const Scene s = scene("dam_break", Preset::paper, 200);
  constexpr int kMax = vulkan::kMaxStepsPerCommandBuffer;

  auto split = make();
  split->load(s.config, s.initial);
  for (int i = 0; i < 3; ++i) split->step(7);
  EXPECT_EQ(split->recorded_step_buffers(), 1) << "a repeated batch size re-records its commands";
  split->step(kMax);
  split->step(5);

  auto whole = make();
  whole->load(s.config, s.initial);
  whole->step(21 + kMax + 5);  // one buffer of kMax steps plus one of the remaining 26
  EXPECT_EQ(whole->recorded_step_buffers(), 2);

  EXPECT_TRUE(same_state(split->read_state(), whole->read_state()));
}

// The guard check is live: kernels told that there are more particles than the buffers hold
// (the paper's missing `i < N` guard, planted) write into the canaries, and they are counted.
TEST_F(VulkanBackendTest, WritesPastTheEndAreCaughtByTheGuardRegions) {
  auto backend = make();
  vulkan::VulkanBackendTestPeer peer(*backend);
  peer.plant_guards(256);
  const Scene s = scene("dam_break", Preset::paper, 1999);  // 16 groups of 128: 49 idle threads
  backend->load(s.config, s.initial);
  backend->step(1);
  EXPECT_EQ(peer.corrupted_guard_bytes(), 0u);
  peer.override_kernel_particle_count(1999 + 4);
  backend->step(1);
  // Four extra particles write 4 x 16 bytes past position, velocity and force and 4 x 4 past
  // density and pressure; at least the w components (0.0) differ from the pattern.
  EXPECT_GE(peer.corrupted_guard_bytes(), 3u * 4u * 4u);
}

TEST_F(VulkanBackendTest, StepBeforeLoadIsAClearError) {
  auto backend = make();
  EXPECT_THROW(backend->step(1), Error);
  EXPECT_THROW(backend->read_state(), Error);
}

}  // namespace
}  // namespace sph::test
