// sph-bench's planning and argument handling, in process: which cases a set of flags produces,
// their names, and which flags are refused before anything runs.
#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include "bench/arguments.hpp"
#include "bench/study.hpp"
#include "core/error.hpp"

namespace sph::bench {
namespace {

const std::vector<std::string> kRegistered = {"cpu", "vulkan", "opengl"};
const std::vector<std::string> kWithDevice = {"cpu", "vulkan", "opengl"};

std::vector<std::string> names(const std::vector<Case>& cases) {
  std::vector<std::string> out;
  for (const auto& c : cases) out.push_back(c.name());
  return out;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

TEST(BenchStudy, DefaultIsThePapersTwoStudiesOnEveryApiBackendInBothModes) {
  const Study s = plan_study({}, kRegistered, kWithDevice);
  EXPECT_EQ(s.kind, "paper");
  EXPECT_EQ(s.backends, (std::vector<std::string>{"vulkan", "opengl"}));  // cpu only when named
  // Table I: 7 counts at wg 128; Fig. 1: 7 sizes at N = 20000; (20000, 128) shared: 13 points.
  EXPECT_EQ(s.cases.size(), 13u * 2u * 2u);
  const auto n = names(s.cases);
  EXPECT_EQ(std::set<std::string>(n.begin(), n.end()).size(), n.size()) << "a case is planned twice";
  for (const char* api : {"vulkan", "opengl"})
    for (const char* mode : {"compute", "frame"}) {
      for (auto count : kPaperCounts)
        EXPECT_TRUE(contains(n, std::string(api) + "/dam_break/brute/n:" + std::to_string(count) +
                                    "/wg:128/mode:" + mode));
      for (auto wg : kPaperWorkgroups)
        EXPECT_TRUE(contains(n, std::string(api) + "/dam_break/brute/n:20000/wg:" + std::to_string(wg) +
                                    "/mode:" + mode));
    }
  for (const auto& c : s.cases) {
    EXPECT_TRUE(c.overrides.empty()) << "the sweep axes travel typed, not as --set keys";
    EXPECT_EQ(c.neighbor, NeighborMode::brute) << "no --neighbour: the preset's own mode";
  }
  // The typed axes reach the configuration.
  for (const auto& c : s.cases) {
    if (c.particles != kPaperFigureParticles || c.backend != "vulkan" || c.mode != Mode::compute) continue;
    EXPECT_EQ(build_case_scene(s, c).config->workgroup_size, c.workgroup) << c.name();
  }
}

TEST(BenchStudy, NamesPutTheBackendFirstAndPairTheApisCaseByCase) {
  StudyOptions o;
  o.sweep = "particles";
  o.counts = "5000";
  o.backends = "opengl,vulkan";  // registry order whatever the flag's
  const Study s = plan_study(o, kRegistered, kWithDevice);
  ASSERT_EQ(s.cases.size(), 4u);
  EXPECT_EQ(s.cases[0].name(), "vulkan/dam_break/brute/n:5000/wg:128/mode:compute");
  EXPECT_EQ(s.cases[1].name(), "opengl/dam_break/brute/n:5000/wg:128/mode:compute");
  EXPECT_EQ(s.cases[2].name(), "vulkan/dam_break/brute/n:5000/wg:128/mode:frame");
}

TEST(BenchStudy, DefaultWithoutAnyGpuDeviceIsAnErrorNotACpuRun) {
  EXPECT_THROW(plan_study({}, kRegistered, {"cpu"}), Unsupported);
  StudyOptions o;
  o.backends = "cpu";
  EXPECT_EQ(plan_study(o, kRegistered, {"cpu"}).backends, std::vector<std::string>{"cpu"});
}

TEST(BenchStudy, ParticleSweepTakesRangesAndKeepsTheOrderGiven) {
  StudyOptions o;
  o.sweep = "particles";
  o.backends = "cpu";
  o.modes = "compute";
  o.counts = "1e4:4e4:x2,5000,10000";
  o.workgroups = "64,256";
  const Study s = plan_study(o, kRegistered, kWithDevice);
  std::vector<std::pair<std::int64_t, std::uint32_t>> points;
  for (const auto& c : s.cases) points.emplace_back(c.particles, c.workgroup);
  EXPECT_EQ(points, (std::vector<std::pair<std::int64_t, std::uint32_t>>{
                        {10000, 64}, {10000, 256}, {20000, 64}, {20000, 256}, {40000, 64}, {40000, 256},
                        {5000, 64}, {5000, 256}}));
}

TEST(BenchStudy, WorkgroupSweepDefaultsToFigureOne) {
  StudyOptions o;
  o.sweep = "workgroup";
  o.backends = "vulkan";
  o.modes = "compute";
  const Study s = plan_study(o, kRegistered, kWithDevice);
  ASSERT_EQ(s.cases.size(), 7u);
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(s.cases[i].particles, 20000);
    EXPECT_EQ(s.cases[i].workgroup, kPaperWorkgroups[i]);
  }
}

TEST(BenchStudy, NeighbourModesAreAnAxisAndReachTheConfiguration) {
  StudyOptions o;
  o.sweep = "particles";
  o.counts = "2000";
  o.backends = "cpu";
  o.modes = "compute";
  o.neighbours = "brute,grid,auto";
  o.overrides = {"dt=5e-5"};
  const Study s = plan_study(o, kRegistered, kWithDevice);
  ASSERT_EQ(s.cases.size(), 3u);
  EXPECT_EQ(s.cases[2].name(), "cpu/dam_break/auto/n:2000/wg:128/mode:compute");
  const Scene grid = build_case_scene(s, s.cases[1]);
  EXPECT_EQ(grid.config->neighbor_mode, NeighborMode::grid);
  EXPECT_EQ(grid.config->dt, static_cast<double>(5e-5f)) << "parameters are rounded to float, as the GPU sees them";
  EXPECT_EQ(grid.config->workgroup_size, 128u);
  EXPECT_EQ(grid.config->particles, 2000);
}

TEST(BenchStudy, BadFlagsAreRefusedWithASentence) {
  auto refuses = [](StudyOptions o, const std::string& expected) {
    if (!o.backends) o.backends = "cpu";
    try {
      plan_study(o, kRegistered, kWithDevice);
      ADD_FAILURE() << "accepted; expected: " << expected;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  StudyOptions o;
  o.backends = "cpu,metal";
  refuses(o, "unknown backend 'metal' (known: cpu, vulkan, opengl)");
  o = {};
  o.sweep = "particles";
  o.counts = "";
  refuses(o, "empty list");
  o.counts = "1000,,2000";
  refuses(o, "empty entry");
  o.counts = "1e4:1e3:x2";
  refuses(o, "does not advance");
  o.counts = "-5";
  refuses(o, "must be positive");
  o.counts = "20000";
  o.workgroups = "70000";
  refuses(o, "out of range");
  o = {};
  o.workgroups = "64";
  refuses(o, "--sweep particles or --sweep workgroup");
  o = {};
  o.modes = "compute,";
  refuses(o, "empty entry");
  o = {};
  o.neighbours = "brute,octree";
  refuses(o, "unknown neighbour mode 'octree'");
  o = {};
  o.overrides = {"workgroup_size=64"};
  refuses(o, "is a sweep axis here: use --wg");
  o = {};
  o.sweep = "particles";
  o.counts = "1e9";
  refuses(o, "exceeds the limit");
}

TEST(BenchStudy, FilterHasGoogleBenchmarksMeaning) {
  StudyOptions o;
  const Study s = plan_study(o, kRegistered, kWithDevice);
  EXPECT_EQ(filter_cases(s.cases, "").size(), s.cases.size());
  EXPECT_EQ(filter_cases(s.cases, "all").size(), s.cases.size());
  const auto vulkan = filter_cases(s.cases, "^vulkan/");
  EXPECT_EQ(vulkan.size(), s.cases.size() / 2);
  for (const auto& c : vulkan) EXPECT_EQ(c.backend, "vulkan");
  const auto not_vulkan = filter_cases(s.cases, "-^vulkan/");
  EXPECT_EQ(not_vulkan.size(), s.cases.size() / 2);
  for (const auto& c : not_vulkan) EXPECT_EQ(c.backend, "opengl");
  EXPECT_EQ(filter_cases(s.cases, "n:20000/wg:(16|1024)/mode:frame$").size(), 4u);
  EXPECT_THROW(filter_cases(s.cases, "(vulkan"), InvalidInput);
}

std::optional<std::string> no_env(const char*) { return std::nullopt; }

TEST(BenchArguments, GoogleBenchmarkFlagsPassThroughAndOutputFlagsAreOurs) {
  const Arguments a = split_arguments({"sph-bench", "--backends", "vulkan", "--benchmark_repetitions=3",
                                       "--benchmark_out=r.json", "--benchmark_out_format=csv", "--wg=64",
                                       "--benchmark_filter=opengl", "--v=2", "--counts="},
                                      no_env);
  EXPECT_EQ(a.ours, (std::vector<std::string>{"sph-bench", "--backends", "vulkan", "--wg=64", "--counts", ""}));
  EXPECT_EQ(a.benchmark, (std::vector<std::string>{"sph-bench", "--benchmark_repetitions=3", "--v=2"}));
  EXPECT_EQ(a.out, "r.json");
  EXPECT_EQ(a.out_format, "csv");
  EXPECT_EQ(a.filter, "opengl");
  EXPECT_FALSE(a.list_tests);
  EXPECT_FALSE(a.help);
}

TEST(BenchArguments, EnvironmentDefaultsLikeGoogleBenchmark) {
  auto env = [](const char* name) -> std::optional<std::string> {
    if (std::string(name) == "BENCHMARK_OUT") return "env.json";
    if (std::string(name) == "BENCHMARK_LIST_TESTS") return "true";
    return std::nullopt;
  };
  Arguments a = split_arguments({"sph-bench"}, env);
  EXPECT_EQ(a.out, "env.json");
  EXPECT_TRUE(a.list_tests);
  a = split_arguments({"sph-bench", "--benchmark_out=flag.json", "--benchmark_list_tests=false"}, env);
  EXPECT_EQ(a.out, "flag.json");
  EXPECT_FALSE(a.list_tests);
}

TEST(BenchArguments, MalformedOutputFlagsAreRefused) {
  EXPECT_THROW(split_arguments({"sph-bench", "--benchmark_out", "r.json"}, no_env), InvalidInput);
  EXPECT_THROW(split_arguments({"sph-bench", "--benchmark_list_tests=maybe"}, no_env), InvalidInput);
  EXPECT_THROW(split_arguments({"sph-bench", "--benchmark_format=xml"}, no_env), InvalidInput);
  EXPECT_THROW(split_arguments({"sph-bench", "--benchmark_time_unit=ps"}, no_env), InvalidInput);
  EXPECT_EQ(split_arguments({"sph-bench", "--benchmark_time_unit=ms"}, no_env).benchmark.back(),
            "--benchmark_time_unit=ms");
  EXPECT_TRUE(split_arguments({"sph-bench", "--help"}, no_env).help);
}

}  // namespace
}  // namespace sph::bench
