#pragma once
// Finished entries are never lost. While a sweep runs, every benchmark that finishes (all its
// repetitions and aggregates) is added to `NAME.partial` beside the results file `NAME`: a
// complete Google Benchmark JSON document, rewritten atomically after each entry (report.py and
// compare.py read it as it is), plus a "sph_bench_partial" object naming the sweep it belongs to.
// The partial file goes once the results file is written. After a crash, a kill or Ctrl-C it
// stays, and the same command with --resume runs only the cases it does not hold.
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sph::bench {

// What makes two runs parts of one sweep: the same cases in the same order and the same
// Google Benchmark flags (repetitions, minimum time, ...). The devices are compared once the
// backends have started (check_devices).
struct SweepIdentity {
  std::vector<std::string> planned;      // every case name, in run order, calibration included
  std::vector<std::string> benchmark_flags;  // the pass-through --benchmark_* flags as given
};

class PartialResults {
 public:
  // `results` is the results file. Without `resume` a partial file already there is refused
  // (InvalidInput: it holds finished work), with it the file is read and checked against
  // `identity` (InvalidInput when it belongs to another sweep or does not parse). A missing
  // file under `resume` means a fresh start.
  PartialResults(const std::filesystem::path& results, SweepIdentity identity, bool resume);

  const std::filesystem::path& path() const { return path_; }
  // Entries kept from an earlier run, valid ones only: entries that ended in an error (a refused
  // configuration costs nothing to ask again; an error from a lost device deserves another try)
  // are run again.
  const std::set<std::string>& resumed() const { return resumed_; }
  std::size_t finished() const { return entries_.size(); }

  // The context of the run now (Google Benchmark's, ours included). Under resume, throws Error
  // when a backend's device, driver or API version differs from the earlier run's.
  void set_context(const nlohmann::json& context);
  // Adds a finished entry and rewrites the file atomically (durably: fsync'd).
  void add(const std::string& name, std::vector<nlohmann::json> runs);
  // The results as one Google Benchmark document: this run's context (with "resumed_entries"
  // when some came from an earlier run), the entries in planned order.
  nlohmann::json document() const;
  // The results file has been written: the partial file is no longer needed.
  void remove();

 private:
  void write() const;

  std::filesystem::path path_;
  SweepIdentity identity_;
  nlohmann::json context_;          // this run's
  nlohmann::json earlier_context_;  // the run that started the file (resume), else null
  std::map<std::string, std::vector<nlohmann::json>> entries_;
  std::set<std::string> resumed_;
};

}  // namespace sph::bench
