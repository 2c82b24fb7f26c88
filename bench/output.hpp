#pragma once
// The results file, written atomically. Google Benchmark opens --benchmark_out itself and writes
// it as it goes, so a crash or Ctrl-C would leave half a JSON document. sph-bench hands Google
// Benchmark a hidden temporary name beside the target instead and renames it only once every
// case has run; on an error, an exit or a fatal signal the temporary file is removed, and an
// earlier file at the target stays untouched. (Finished entries are kept meanwhile in a partial
// file beside it, see partial.hpp.)
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <nlohmann/json_fwd.hpp>

namespace sph::bench {

// Ctrl-C during a sweep: once armed, the first SIGINT asks the run to stop after the benchmark
// running now (interrupt_requested() turns true; the runner skips every later case), so what is
// done is kept; a second SIGINT ends the process at once, like any other terminating signal.
void stop_after_current_on_sigint();
bool interrupt_requested();
// The error message of a case skipped after an interruption. Reporters drop such entries: they
// never ran.
inline constexpr const char* kNotRunInterrupted = "not run: the sweep was interrupted";

// Google Benchmark's JSON for `runs` and for its context (the "context" object), for files that
// sph-bench writes itself (the partial file, merged results). Throws sph::Error if the JSON
// reporter's output does not parse.
std::vector<nlohmann::json> runs_as_json(const std::vector<benchmark::BenchmarkReporter::Run>& runs);
nlohmann::json context_as_json(const benchmark::BenchmarkReporter::Context& context);

// Forwards to another reporter with each run's name as sph-bench builds it: Google Benchmark
// appends "/manual_time" to benchmarks timed manually, which every one of ours is. Entries of
// cases skipped after an interruption are dropped. With listeners, it also hands on the context
// and each finished entry (the partial file's feed).
class NameReporter : public benchmark::BenchmarkReporter {
 public:
  struct Listeners {
    std::function<void(const Context&)> context;
    std::function<void(const std::vector<Run>&)> entry;
  };
  explicit NameReporter(std::unique_ptr<benchmark::BenchmarkReporter> inner, Listeners listeners = {});
  bool ReportContext(const Context& context) override;
  void ReportRuns(const std::vector<Run>& runs) override;
  void Finalize() override;

 private:
  std::unique_ptr<benchmark::BenchmarkReporter> inner_;
  Listeners listeners_;
};

class ResultFile {
 public:
  // Checks up front that `path` can be written and that `format` is json, csv or console
  // (InvalidInput otherwise), and installs the cleanup for exits and fatal signals.
  ResultFile(std::filesystem::path path, std::string format);
  ~ResultFile();  // removes the temporary file unless committed
  ResultFile(const ResultFile&) = delete;
  ResultFile& operator=(const ResultFile&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temp_path() const { return temp_; }
  const std::string& format() const { return format_; }
  // The reporter that writes this file's format (names without Google Benchmark's
  // "/manual_time" suffix, see NameReporter), telling `listeners` what it writes.
  std::unique_ptr<benchmark::BenchmarkReporter> make_reporter(NameReporter::Listeners listeners = {}) const;
  // Renames the temporary file onto the target; throws sph::Error when that fails.
  void commit();
  // Writes `document` to the target atomically instead of Google Benchmark's file (a resumed
  // sweep's merged results) and removes the temporary file.
  void commit(const nlohmann::json& document);

 private:
  std::filesystem::path path_, temp_;
  std::string format_;
  bool committed_ = false;
};

}  // namespace sph::bench
