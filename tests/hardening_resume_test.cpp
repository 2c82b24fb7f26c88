// Results are never lost: a sweep killed half way keeps its finished entries in
// NAME.partial and `--resume` runs only the rest, giving the same results file as an uninterrupted
// run; Ctrl-C finishes the benchmark that runs, keeps what is done and exits 130; after success no
// partial or temporary file is left. The real sph-bench binary runs on the CPU reference.
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <set>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/process_support.hpp"

namespace sph::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string slurp(const fs::path& p) { return read_text(p); }

// A scratch directory with a logs/ folder for the children's output.
class ScratchDir : public TempDir {
 public:
  ScratchDir() : TempDir("sph-hardening") { fs::create_directories(path() / "logs"); }
  // Every name in the directory but logs/.
  std::set<std::string> files() const {
    std::set<std::string> out;
    for (const auto& name : entries())
      if (name != "logs") out.insert(name);
    return out;
  }
};

// sph-bench as a child process; stdout and stderr go to logs/<tag>.out and .err.
class Bench : public ChildProcess {
 public:
  Bench(const ScratchDir& dir, const std::string& tag, std::vector<std::string> args)
      : ChildProcess(with_exe(std::move(args)), dir.path() / "logs" / (tag + ".out"),
                     dir.path() / "logs" / (tag + ".err")) {}

 private:
  static std::vector<std::string> with_exe(std::vector<std::string> args) {
    args.insert(args.begin(), SPH_BENCH_EXE);
    return args;
  }
};

// Five benchmarks (the calibration first): the small ones finish in a fraction of a second each,
// the N = 6000/7000 ones (brute force on the CPU reference) take long enough to be stopped in.
std::vector<std::string> sweep(const fs::path& results, std::vector<std::string> more = {}) {
  std::vector<std::string> args = {"--calibration", "--backends", "cpu", "--sweep", "particles", "--counts",
                                   "300,400,6000,7000", "--mode", "compute", "--batch-ms", "1",
                                   "--benchmark_min_time=0.2", "--benchmark_out=" + results.string()};
  args.insert(args.end(), more.begin(), more.end());
  return args;
}
const std::vector<std::string> kPlanned = {
    "calibration/cpu_reference/dam_break/brute/n:1000", "cpu/dam_break/brute/n:300/wg:128/mode:compute",
    "cpu/dam_break/brute/n:400/wg:128/mode:compute", "cpu/dam_break/brute/n:6000/wg:128/mode:compute",
    "cpu/dam_break/brute/n:7000/wg:128/mode:compute"};

// The partial file's entries, or an empty document while it does not exist or is being renamed.
json read_partial(const fs::path& partial) {
  const json doc = json::parse(slurp(partial), nullptr, false);
  return doc.is_discarded() ? json() : doc;
}

// (Spelled with contains/at: json::value inlined here trips GCC 12's -Wnull-dereference.)
std::size_t finished_in(const json& partial_doc) {
  if (!partial_doc.is_object() || !partial_doc.contains("sph_bench_partial")) return 0;
  return partial_doc.at("sph_bench_partial").at("finished").get<std::size_t>();
}
bool errored(const json& run) { return run.contains("error_occurred") && run.at("error_occurred").get<bool>(); }

// Waits until the partial file holds `count` finished entries; false after 60 s.
bool wait_for_finished(const fs::path& partial, std::size_t count) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    if (finished_in(read_partial(partial)) >= count) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

std::vector<std::string> names_of(const json& results) {
  std::vector<std::string> out;
  for (const auto& b : results.at("benchmarks")) out.push_back(b.at("run_name"));
  return out;
}

std::set<std::string> keys_of(const json& object) {
  std::set<std::string> out;
  for (const auto& [key, value] : object.items()) out.insert(key);
  return out;
}

json entry(const json& results, const std::string& name) {
  for (const auto& b : results.at("benchmarks"))
    if (b.at("run_name") == name) return b;
  return json();
}

TEST(HardeningResume, AKilledSweepResumesWithoutRedoingFinishedEntriesAndWritesTheSameSchema) {
  ScratchDir dir;
  const fs::path results = dir.path() / "results.json";
  const fs::path partial = dir.path() / "results.json.partial";

  // The reference: the same sweep, uninterrupted. Nothing but the results file is left.
  const fs::path fresh = dir.path() / "fresh.json";
  Bench whole(dir, "fresh", sweep(fresh));
  ASSERT_EQ(whole.wait(), 0) << whole.err();
  EXPECT_EQ(dir.files(), (std::set<std::string>{"fresh.json"})) << "no partial or temporary file after success";
  const json expected = json::parse(slurp(fresh));
  ASSERT_EQ(names_of(expected), kPlanned);

  // Killed (SIGKILL: no handler runs) once three entries are done.
  Bench killed(dir, "killed", sweep(results));
  ASSERT_TRUE(wait_for_finished(partial, 3)) << killed.err();
  ::kill(killed.pid(), SIGKILL);
  ASSERT_EQ(killed.wait(), 128 + SIGKILL);
  const json kept = read_partial(partial);
  ASSERT_TRUE(kept.is_object());
  const std::size_t finished = finished_in(kept);
  ASSERT_GE(finished, 3u);
  ASSERT_LT(finished, kPlanned.size()) << "the kill came too late to test anything";
  EXPECT_FALSE(fs::exists(results));

  // Without --resume the finished work is not overwritten: refused, one line, exit 2.
  Bench refused(dir, "refused", sweep(results));
  EXPECT_EQ(refused.wait(), 2);
  EXPECT_NE(refused.err().find("add --resume"), std::string::npos) << refused.err();
  // A different sweep does not resume this one.
  Bench other(dir, "other", {"--backends", "cpu", "--sweep", "particles", "--counts", "300", "--mode", "compute",
                             "--resume", "--benchmark_out=" + results.string()});
  EXPECT_EQ(other.wait(), 2);
  EXPECT_NE(other.err().find("belongs to another sweep"), std::string::npos) << other.err();

  Bench resumed(dir, "resumed", sweep(results, {"--resume"}));
  ASSERT_EQ(resumed.wait(), 0) << resumed.err();
  const std::string log = resumed.err();
  EXPECT_NE(log.find("resuming: " + std::to_string(finished) + " of 5 benchmarks already done"), std::string::npos)
      << log;
  // What had finished does not run again; the rest does.
  for (std::size_t i = 0; i < kPlanned.size(); ++i) {
    const bool ran = log.find("] " + kPlanned[i] + "  (elapsed") != std::string::npos;
    EXPECT_EQ(ran, i >= finished) << kPlanned[i] << "\n" << log;
  }
  EXPECT_EQ(dir.files(), (std::set<std::string>{"fresh.json", "results.json"}))
      << "the partial and temporary files are gone";

  const json got = json::parse(slurp(results));
  EXPECT_EQ(names_of(got), kPlanned) << "every entry, in planned order";
  for (std::size_t i = 0; i < kPlanned.size(); ++i) {
    SCOPED_TRACE(kPlanned[i]);
    const json e = entry(got, kPlanned[i]);
    EXPECT_EQ(keys_of(e), keys_of(entry(expected, kPlanned[i]))) << "the same fields as an uninterrupted run's";
    EXPECT_FALSE(errored(e)) << e.dump();
    // Finished entries are the killed run's, byte for byte (a rerun would time differently).
    if (i < finished) {
      EXPECT_EQ(e, entry(kept, kPlanned[i]));
    }
  }
  std::set<std::string> context_keys = keys_of(expected.at("context"));
  context_keys.insert("resumed_entries");
  EXPECT_EQ(keys_of(got.at("context")), context_keys);
  EXPECT_EQ(keys_of(got), (std::set<std::string>{"context", "benchmarks"}));
}

TEST(HardeningResume, CtrlCFinishesTheRunningBenchmarkKeepsWhatIsDoneAndExits130) {
  ScratchDir dir;
  const fs::path results = dir.path() / "results.json";
  const fs::path partial = dir.path() / "results.json.partial";
  { std::ofstream(results) << "previous results\n"; }

  Bench b(dir, "interrupted", sweep(results));
  ASSERT_TRUE(wait_for_finished(partial, 3)) << b.err();
  // The fourth benchmark (N = 6000) runs now; the interrupt lets it finish and stops the sweep.
  ::kill(b.pid(), SIGINT);
  ASSERT_EQ(b.wait(), 130) << b.err();
  const std::string log = b.err();
  EXPECT_NE(log.find("interrupted after"), std::string::npos) << log;
  EXPECT_NE(log.find("--resume"), std::string::npos) << log;
  const json kept = read_partial(partial);
  ASSERT_TRUE(kept.is_object());
  const auto names = names_of(kept);
  ASSERT_GE(names.size(), 3u);
  ASSERT_LT(names.size(), kPlanned.size()) << "the interrupt came too late to test anything";
  EXPECT_EQ(names, std::vector<std::string>(kPlanned.begin(), kPlanned.begin() + static_cast<long>(names.size())));
  // The benchmark running at the interrupt finished and is kept (it was the last one started).
  const std::string last_started = kPlanned[names.size() - 1];
  EXPECT_NE(log.find("] " + last_started + "  (elapsed"), std::string::npos) << log;
  EXPECT_EQ(log.find("] " + kPlanned[names.size()] + "  (elapsed"), std::string::npos)
      << "nothing starts after the interrupt\n" << log;
  for (const auto& run : kept.at("benchmarks")) EXPECT_FALSE(errored(run)) << run.dump();
  // The incomplete sweep does not replace the earlier results file, and no temporary file is left.
  EXPECT_EQ(slurp(results), "previous results\n");
  EXPECT_EQ(dir.files(), (std::set<std::string>{"results.json", "results.json.partial"}));

  Bench resumed(dir, "resumed", sweep(results, {"--resume"}));
  ASSERT_EQ(resumed.wait(), 0) << resumed.err();
  EXPECT_EQ(names_of(json::parse(slurp(results))), kPlanned);
  EXPECT_EQ(dir.files(), (std::set<std::string>{"results.json"}));
}

// An entry's runs as Google Benchmark writes them: each repetition, then each aggregate.
std::vector<std::string> shape_of(const json& results) {
  std::vector<std::string> out;
  for (const auto& b : results.at("benchmarks"))
    out.push_back(b.at("run_name").get<std::string>() + " " + b.at("run_type").get<std::string>() + " " +
                  (b.contains("aggregate_name") ? b.at("aggregate_name").get<std::string>()
                                                : std::to_string(b.at("repetition_index").get<int>())));
  return out;
}

TEST(HardeningResume, WithRepetitionsAResumedFileHoldsEveryRepetitionAndAggregateAsAnUninterruptedOne) {
  ScratchDir dir;
  // Google Benchmark reports each repetition, then (in a second call) the aggregates: the partial
  // file must keep both, so that a resumed file has what compare.py's U test needs.
  auto reps_sweep = [&](const fs::path& results, std::vector<std::string> more = {}) {
    std::vector<std::string> args = {"--backends", "cpu", "--sweep", "particles", "--counts", "300,400,4000",
                                     "--mode", "compute", "--batch-ms", "1", "--benchmark_min_time=0.05",
                                     "--benchmark_repetitions=2", "--benchmark_out=" + results.string()};
    args.insert(args.end(), more.begin(), more.end());
    return args;
  };
  const fs::path fresh = dir.path() / "fresh.json";
  Bench whole(dir, "fresh", reps_sweep(fresh));
  ASSERT_EQ(whole.wait(), 0) << whole.err();
  const json expected = json::parse(slurp(fresh));
  // 3 cases x (2 repetitions + mean, median, stddev, cv).
  ASSERT_EQ(expected.at("benchmarks").size(), 18u) << expected.dump(1);

  const fs::path results = dir.path() / "results.json";
  const fs::path partial = dir.path() / "results.json.partial";
  Bench killed(dir, "killed", reps_sweep(results));
  ASSERT_TRUE(wait_for_finished(partial, 2)) << killed.err();
  ::kill(killed.pid(), SIGKILL);
  ASSERT_EQ(killed.wait(), 128 + SIGKILL);
  const json kept = read_partial(partial);
  ASSERT_EQ(finished_in(kept), 2u) << "the kill came too late to test anything";
  // The two finished entries are whole in the partial file: repetitions and aggregates.
  const auto all = shape_of(expected);
  EXPECT_EQ(shape_of(kept), std::vector<std::string>(all.begin(), all.begin() + 12));

  Bench resumed(dir, "resumed", reps_sweep(results, {"--resume"}));
  ASSERT_EQ(resumed.wait(), 0) << resumed.err();
  const json got = json::parse(slurp(results));
  EXPECT_EQ(shape_of(got), all) << "entry for entry as the uninterrupted file";
  for (std::size_t i = 0; i < 12; ++i) EXPECT_EQ(got.at("benchmarks")[i], kept.at("benchmarks")[i]);
}

TEST(HardeningResume, ASecondSweepWritingTheSameFileIsRefusedAndTheFirstKeepsIt) {
  ScratchDir dir;
  const fs::path results = dir.path() / "results.json";
  const fs::path partial = dir.path() / "results.json.partial";
  // The first benchmark is quick, the second runs long enough for the other sweep to start.
  const std::vector<std::string> two = {"--backends", "cpu", "--sweep", "particles", "--counts", "300,5000",
                                        "--mode", "compute", "--batch-ms", "1", "--benchmark_min_time=0.3",
                                        "--benchmark_out=" + results.string()};
  Bench first(dir, "first", two);
  ASSERT_TRUE(wait_for_finished(partial, 1)) << first.err();
  Bench second(dir, "second", two);
  EXPECT_EQ(second.wait(), 1);
  EXPECT_NE(second.err().find("is being written by another sph-bench (process " + std::to_string(first.pid()) + ")"),
            std::string::npos)
      << second.err();
  // The refused sweep ran nothing and touched nothing.
  EXPECT_EQ(second.err().find("sph-bench: ["), std::string::npos) << second.err();
  ASSERT_EQ(first.wait(), 0) << first.err();
  EXPECT_EQ(names_of(json::parse(slurp(results))),
            (std::vector<std::string>{"cpu/dam_break/brute/n:300/wg:128/mode:compute",
                                      "cpu/dam_break/brute/n:5000/wg:128/mode:compute"}));
  EXPECT_EQ(dir.files(), (std::set<std::string>{"results.json"})) << "no lock, partial or temporary file left";
  // Once the first is done, the file is free again.
  Bench third(dir, "third", {"--backends", "cpu", "--sweep", "particles", "--counts", "300", "--mode", "compute",
                             "--batch-ms", "1", "--benchmark_min_time=0.01", "--benchmark_out=" + results.string()});
  EXPECT_EQ(third.wait(), 0) << third.err();
}

}  // namespace
}  // namespace sph::test
