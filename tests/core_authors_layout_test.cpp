// layout=authors: the paper programs' own particle layout at any N. Their initial positions are
// generated here, independently of core/scene.cpp, from the rule their initialisation loop
// follows: a column counter and a row counter, the column wrapping into the next row after 100
// (dam break) or 125 (cube drop) particles, each position x0 + r*2*column and y0 +/- r*2*row in
// float with r = 0.005. The scene must equal that bitwise at every N, keep the particles that it
// puts outside the box (counted, with a warning) and be refused where the rule does not exist. The
// blow-up detector judges those particles apart and still flags blow-ups of the others.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/metrics.hpp"
#include "core/reference_solver.hpp"
#include "tests/support.hpp"

namespace sph {
namespace {

// One of the paper programs' two test cases as their initialisation loop fills it.
struct TheirLattice {
  const char* scene;
  float x0, y0;
  int row_sign;  // +1: rows from the floor upwards; -1: from the top wall downwards
  int columns;
};
constexpr TheirLattice kDamBreak{"dam_break", -1.0f, -1.0f, +1, 100};
constexpr TheirLattice kCubeDrop{"cube_drop", -0.625f, 1.0f, -1, 125};

struct Point {
  float x, y;
};

std::vector<Point> their_positions(const TheirLattice& t, std::int64_t n) {
  constexpr float r = 0.005f;
  std::vector<Point> out;
  out.reserve(static_cast<std::size_t>(n));
  int x = 0, y = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    // Their expression r * 2 * x, with the product rounded to float before the sum, as their build
    // did (volatile: no fused multiply-add here either).
    volatile float across = r * 2 * static_cast<float>(x);
    volatile float along = r * 2 * static_cast<float>(y);
    out.push_back({t.x0 + across, t.row_sign > 0 ? t.y0 + along : t.y0 - along});
    if (++x >= t.columns) {
      x = 0;
      ++y;
    }
  }
  return out;
}

Scene authors(const char* scene, std::int64_t n, Overrides o = {}) {
  o["layout"] = "authors";
  return test::scene(scene, Preset::paper, n, o);
}

// Whether a coordinate of ours is exactly their float: the double holds a float, and that
// float's bits are theirs.
bool same_bits(double ours, float theirs) {
  return static_cast<double>(static_cast<float>(ours)) == ours &&
         std::bit_cast<std::uint32_t>(static_cast<float>(ours)) == std::bit_cast<std::uint32_t>(theirs);
}

// Particles of `s` whose position is not bitwise theirs (or whose velocity is not zero, or whose
// z is not 0).
std::int64_t differing(const ParticleState& s, const std::vector<Point>& theirs) {
  std::int64_t count = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!same_bits(s.position[i].x, theirs[i].x) || !same_bits(s.position[i].y, theirs[i].y) ||
        s.position[i].z != 0.0 || s.velocity[i] != glm::dvec3(0.0))
      ++count;
  return count;
}

TEST(CoreAuthorsLayout, StartAtTwentyThousandIsBitwiseTheirs) {
  // The scaled layout computes the same lattice in double and rounds once: it differs from theirs
  // by one float ulp at 14600 of the dam break's 20000 particles and 15839 of the cube drop's,
  // so this comparison tells the two arithmetics apart.
  for (const auto& [t, scaled_differs] : {std::pair{kDamBreak, 14600}, std::pair{kCubeDrop, 15839}}) {
    SCOPED_TRACE(t.scene);
    const auto theirs = their_positions(t, 20000);
    const Scene s = authors(t.scene, 20000);
    ASSERT_EQ(s.initial.size(), 20000u);
    EXPECT_EQ(differing(s.initial, theirs), 0);
    EXPECT_TRUE(s.started_outside.empty());
    EXPECT_TRUE(s.warnings.empty());
    const Scene scaled = test::scene(t.scene, Preset::paper, 20000);
    EXPECT_EQ(differing(scaled.initial, theirs), scaled_differs);
    double worst = 0.0;
    for (std::size_t i = 0; i < theirs.size(); ++i)
      worst = std::max({worst, std::abs(scaled.initial.position[i].x - static_cast<double>(theirs[i].x)),
                        std::abs(scaled.initial.position[i].y - static_cast<double>(theirs[i].y))});
    EXPECT_LE(worst, 1.2e-7) << "one float ulp of a coordinate below 2 in magnitude";
    // The paper's constants, as the scaled layout has them at its own N = 20000.
    EXPECT_EQ(s.spacing, scaled.spacing);
    EXPECT_EQ(s.config->h, scaled.config->h);
    EXPECT_EQ(s.config->mass, scaled.config->mass);
    EXPECT_EQ(s.config->dt, scaled.config->dt);
  }
}

TEST(CoreAuthorsLayout, OtherCountsFillRowsOfTheFixedLattice) {
  for (const auto& t : {kDamBreak, kCubeDrop}) {
    for (const std::int64_t n : {1, 5000, 12345, 30000, 60000}) {
      SCOPED_TRACE(testing::Message() << t.scene << " N = " << n);
      const Scene s = authors(t.scene, n);
      ASSERT_EQ(static_cast<std::int64_t>(s.initial.size()), n);
      EXPECT_EQ(differing(s.initial, their_positions(t, n)), 0);
      // Their constants are compile-time values: no scaling with N.
      EXPECT_EQ(s.spacing, 0.01);
      EXPECT_EQ(s.config->h, static_cast<double>(0.02f));
      EXPECT_EQ(s.config->mass, static_cast<double>(0.02f));
      EXPECT_EQ(s.config->dt, static_cast<double>(1e-4f));
      EXPECT_EQ(s.config->particles, n);
      // The last particle: column (N - 1) mod C of row (N - 1) / C, which holds the remainder.
      const auto last = static_cast<std::size_t>(n - 1);
      EXPECT_NEAR(s.initial.position[last].x, static_cast<double>(t.x0) + 0.01 * static_cast<double>((n - 1) % t.columns), 1e-6);
      EXPECT_NEAR(s.initial.position[last].y, static_cast<double>(t.y0) + t.row_sign * 0.01 * static_cast<double>((n - 1) / t.columns),
                  1e-6);
    }
  }
  // At N = 5000 the scaled layout is a 50 x 100 lattice at twice the spacing; theirs is 100 x 50.
  const Scene scaled = test::scene("dam_break", Preset::paper, 5000);
  const Scene theirs = authors("dam_break", 5000);
  EXPECT_NEAR(scaled.spacing, 0.02, 1e-12);
  EXPECT_NEAR(scaled.initial.position[50].y, -0.98, 1e-6);  // the second row starts at particle 50
  EXPECT_NEAR(theirs.initial.position[100].y, -0.99, 1e-6);  // theirs at particle 100
}

// Past the rows that fit the box their lattice goes on: rows beyond row 200 (y = -1 + 0.01 * 200
// is exactly 1 in float, on the top wall) lie above the box in the dam break and below the floor
// in the cube drop. They are kept, listed and named in a warning.
TEST(CoreAuthorsLayout, ParticlesBeyondTheBoxAreKeptAndCounted) {
  for (const auto& t : {kDamBreak, kCubeDrop}) {
    for (const std::int64_t n : {20000, 20100, 20101, 30000, 40000, 60000}) {
      SCOPED_TRACE(testing::Message() << t.scene << " N = " << n);
      const std::int64_t expected = std::max<std::int64_t>(0, n - 201 * static_cast<std::int64_t>(t.columns));
      const auto theirs = their_positions(t, n);
      std::int64_t theirs_outside = 0;
      for (const auto& p : theirs) theirs_outside += (p.x < -1.0f || p.x > 1.0f || p.y < -1.0f || p.y > 1.0f) ? 1 : 0;
      EXPECT_EQ(theirs_outside, expected);
      const Scene s = authors(t.scene, n);
      ASSERT_EQ(static_cast<std::int64_t>(s.started_outside.size()), expected);
      for (std::size_t k = 0; k < s.started_outside.size(); ++k)
        ASSERT_EQ(s.started_outside[k], static_cast<std::size_t>(n - expected) + k) << "the trailing rows";
      if (expected == 0) {
        EXPECT_TRUE(s.warnings.empty());
        continue;
      }
      ASSERT_EQ(s.warnings.size(), 1u);
      EXPECT_NE(s.warnings[0].find(std::to_string(expected) + " of " + std::to_string(n) + " particles"),
                std::string::npos)
          << s.warnings[0];
      EXPECT_NE(s.warnings[0].find(t.row_sign > 0 ? "above the top wall" : "below the floor"), std::string::npos)
          << s.warnings[0];
    }
  }
  // A third to two thirds of the particles at the counts of the paper's Table I above 20000.
  EXPECT_EQ(authors("dam_break", 30000).started_outside.size(), 9900u);
  EXPECT_EQ(authors("dam_break", 60000).started_outside.size(), 39900u);
  // The scaled layout keeps every particle inside at every count.
  EXPECT_TRUE(test::scene("dam_break", Preset::paper, 60000).started_outside.empty());
}

TEST(CoreAuthorsLayout, AppliesToThePaperGeometryOnlyAndIsRefusedElsewhere) {
  auto refused = [](const std::string& scene, Preset preset, const Overrides& o, const std::string& words) {
    SCOPED_TRACE(scene);
    try {
      build_scene(find_builtin_scene(scene), preset, 1000, o);
      ADD_FAILURE() << "accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  refused("dam_break", Preset::physical, {{"layout", "authors"}}, "needs --preset paper");
  refused("hydrostatic", Preset::paper, {{"layout", "authors"}}, "scene 'hydrostatic' is neither");
  refused("martin_moyce", Preset::paper, {{"layout", "authors"}}, "dam_break and cube_drop");
  refused("dam_break", Preset::paper, {{"layout", "authors"}, {"hydrostatic_start", true}}, "hydrostatic_start");
  refused("dam_break", Preset::paper, {{"layout", "theirs"}}, "must be scaled or authors");
  refused("dam_break", Preset::paper, {{"layout", 1}}, "must be scaled or authors");
  Overrides parsed;
  EXPECT_THROW(parse_override("layuot=authors", parsed), InvalidInput);
  parse_override("layout=authors", parsed);
  EXPECT_EQ(parsed.at("layout"), "authors");

  // layout=scaled is the default.
  const Scene by_default = test::scene("cube_drop", Preset::paper, 5000);
  const Scene scaled = test::scene("cube_drop", Preset::paper, 5000, {{"layout", "scaled"}});
  EXPECT_EQ(by_default.initial.position, scaled.initial.position);

  // A scene file with the paper's geometry under another name gets their lattice too.
  nlohmann::json j = scene_to_json(find_builtin_scene("cube_drop"));
  j["name"] = "my_cube";
  const Scene copy = build_scene(scene_from_json(j), Preset::paper, 30000, {{"layout", "authors"}});
  EXPECT_EQ(differing(copy.initial, their_positions(kCubeDrop, 30000)), 0);
  // Another block is another scene.
  j["blocks"][0]["min"][0] = -0.5;
  EXPECT_THROW(build_scene(scene_from_json(j), Preset::paper, 1000, {{"layout", "authors"}}), InvalidInput);
}

// The GPU backends start from the same bits: the state read back after loading is theirs.
TEST(CoreAuthorsLayout, BackendsLoadTheirStartBitwise) {
  const Scene s = authors("cube_drop", 20000);
  const auto theirs = their_positions(kCubeDrop, 20000);
  for (const auto& name : test::api_backends()) {
    SCOPED_TRACE(name);
    if (!test::backend_available(name)) continue;
    auto backend = BackendRegistry::instance().create(name, test::strict_options());
    backend->load(s.config, s.initial);
    EXPECT_EQ(differing(backend->read_state(), theirs), 0);
  }
}

// ---- the blow-up detector --------------------------------------------------------------

struct CpuRun {
  StabilityVerdict verdict;
  ParticleState state;
};

CpuRun run_cpu(const Scene& s, int steps, int every = 10) {
  ReferenceSolver solver(s.config, s.initial);
  BlowUpDetector detector(s.config, s.started_outside);
  detector.check(0, s.initial);
  for (int k = 1; k <= steps; ++k) {
    solver.step();
    if (k % every == 0 && !detector.check(k, solver.state())) break;
  }
  return {detector.verdict(), solver.state()};
}

// In the first step the paper's one-wall clamp puts the rows beyond the box onto the wall, in
// each column a few points of up to 399 coincident particles. Our kernels give coincident
// particles a zero pair pressure force, so none of them becomes NaN (the paper's programs turn
// them into NaN within two steps); their pressure pushes the rest down. Judged apart, they make no
// blow-up: the run stays a run.
TEST(CoreAuthorsLayoutDetector, ParticlesThatStartedOutsideAreJudgedApart) {
  const Scene s = authors("dam_break", 30000, {{"neighbor", "grid"}});
  ASSERT_EQ(s.started_outside.size(), 9900u);
  const CpuRun r = run_cpu(s, 60);
  std::printf("[ measured ] authors dam_break N=30000, 60 steps: %s%s%s\n",
              r.verdict.stable ? "stable" : r.verdict.message.c_str(), r.verdict.warning.empty() ? "" : "; ",
              r.verdict.warning.c_str());
  EXPECT_TRUE(r.verdict.stable) << r.verdict.message;
  EXPECT_EQ(r.verdict.started_outside, 9900);
  EXPECT_EQ(r.verdict.started_outside_non_finite, 0);
  std::int64_t on_the_wall = 0;
  for (const std::size_t i : s.started_outside) on_the_wall += r.state.position[i].y <= 1.0 ? 1 : 0;
  EXPECT_EQ(on_the_wall, 9900) << "the one-wall clamp brought them all into the box";
  // The same detector without the list sees the initial state as escaped (up to 49 h above).
  BlowUpDetector blind(s.config);
  EXPECT_FALSE(blind.check(0, s.initial));
  EXPECT_EQ(blind.verdict().reason, BlowUp::escaped);
}

TEST(CoreAuthorsLayoutDetector, BlowUpsOfTheParticlesThatStartedInsideAreStillFlagged) {
  const Scene s = authors("dam_break", 30000, {{"neighbor", "grid"}});
  const CpuRun r = run_cpu(s, 20);
  ASSERT_TRUE(r.verdict.stable) << r.verdict.message;
  const std::size_t inside = 12345, outside = s.started_outside.front() + 77;
  auto judged = [&](const ParticleState& state) {
    BlowUpDetector d(s.config, s.started_outside);
    d.check(0, s.initial);
    d.check(20, state);
    return d.verdict();
  };
  {  // NaN among those that started outside: counted, not a blow-up.
    ParticleState st = r.state;
    st.velocity[outside].y = std::numeric_limits<double>::quiet_NaN();
    const StabilityVerdict v = judged(st);
    EXPECT_TRUE(v.stable) << v.message;
    EXPECT_EQ(v.started_outside_non_finite, 1);
  }
  {  // NaN among the others: a blow-up naming the particle.
    ParticleState st = r.state;
    st.position[inside].x = std::numeric_limits<double>::quiet_NaN();
    const StabilityVerdict v = judged(st);
    EXPECT_EQ(v.reason, BlowUp::non_finite);
    EXPECT_NE(v.message.find("particle 12345 "), std::string::npos) << v.message;
  }
  {  // One of the others 3 h above the box: escaped.
    ParticleState st = r.state;
    st.position[inside].y = 1.0 + 3.0 * s.config->h;
    EXPECT_EQ(judged(st).reason, BlowUp::escaped);
  }
  {  // Faster than the scene's energy allows (10 h a step): the particles judged apart do work
     // on the others that no energy bound covers, so a warning only; without particles outside
     // the box the same speed is a blow-up.
    ParticleState st = r.state;
    st.velocity[inside] = {0.0, -2000.0, 0.0};
    const StabilityVerdict v = judged(st);
    EXPECT_TRUE(v.stable) << v.message;
    EXPECT_NE(v.warning.find("pushed by the 9900 particles that started outside the box"), std::string::npos)
        << v.warning;
    const Scene fits = authors("dam_break", 20000, {{"neighbor", "grid"}});
    const CpuRun fine = run_cpu(fits, 10);
    ASSERT_TRUE(fine.verdict.stable) << fine.verdict.message;
    ParticleState fast = fine.state;
    fast.velocity[inside] = {0.0, -2000.0, 0.0};
    BlowUpDetector d(fits.config, fits.started_outside);
    d.check(0, fits.initial);
    EXPECT_FALSE(d.check(10, fast));
    EXPECT_EQ(d.verdict().reason, BlowUp::fast_move);
  }
  {  // A real instability: ten times the paper's dt.
    const Scene coarse = authors("dam_break", 30000, {{"neighbor", "grid"}, {"dt", 1e-3}});
    const CpuRun unstable = run_cpu(coarse, 200, 5);
    std::printf("[ measured ] authors dam_break N=30000, dt 1e-3: %s\n",
                unstable.verdict.stable ? "stable" : unstable.verdict.message.c_str());
    EXPECT_FALSE(unstable.verdict.stable);
  }
}

}  // namespace
}  // namespace sph
