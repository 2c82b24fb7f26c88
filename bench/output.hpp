#pragma once
// The results file, by the output rule of core/io.hpp: a regular file (or a new name) is written
// to a temporary file beside the target and renamed onto it only once every case has run, after
// checking that every byte was written and syncing it; on an error, an exit or a fatal signal the
// temporary file is removed and an earlier file at the target stays untouched. "-" is stdout; a
// character device or a FIFO is written straight through. Google Benchmark would open
// --benchmark_out itself and never check its writes, so sph-bench writes the file: its reporter's
// stream is ours. A regular target is locked for the sweep, so a second sweep writing the same file
// is refused. (Finished entries are kept meanwhile in a partial file beside it, see partial.hpp.)
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <nlohmann/json_fwd.hpp>

#include "core/io.hpp"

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

// What Google Benchmark is told to open as --benchmark_out when sph-bench writes the file itself:
// it insists on opening one when a file reporter is given, and writes nothing to it.
inline constexpr const char* kDiscardedOutput = "/dev/null";

// Forwards to another reporter with each run's name as sph-bench builds it: Google Benchmark
// appends "/manual_time" to benchmarks timed manually, which every one of ours is. Entries of
// cases skipped after an interruption are dropped. With `stream`, the inner reporter writes there
// instead of Google Benchmark's stream. With listeners, it also hands on the context and each
// finished entry (the partial file's feed): all its runs together, the repetitions and the
// aggregates that Google Benchmark reports separately.
class NameReporter : public benchmark::BenchmarkReporter {
 public:
  struct Listeners {
    std::function<void(const Context&)> context;
    std::function<void(const std::vector<Run>&)> entry;
  };
  explicit NameReporter(std::unique_ptr<benchmark::BenchmarkReporter> inner, Listeners listeners = {},
                        std::ostream* stream = nullptr);
  bool ReportContext(const Context& context) override;
  void ReportRuns(const std::vector<Run>& runs) override;
  void Finalize() override;

 private:
  void hand_on_pending();
  std::unique_ptr<benchmark::BenchmarkReporter> inner_;
  Listeners listeners_;
  std::ostream* stream_;
  std::vector<Run> pending_;  // an entry whose aggregates are still to come
  std::string dropped_;       // the entry dropped after an interruption (its aggregates go too)
};

class ResultFile {
 public:
  // Checks up front that `path` can be written and that `format` is json, csv or console
  // (InvalidInput otherwise), takes the lock of a regular target (Error when another sweep holds
  // it), and installs the cleanup for exits and fatal signals.
  ResultFile(std::filesystem::path path, std::string format);
  ~ResultFile();  // removes the temporary file unless committed, releases the lock
  ResultFile(const ResultFile&) = delete;
  ResultFile& operator=(const ResultFile&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // The file written or replaced (symlinks followed).
  const std::filesystem::path& target() const { return file_->target().target; }
  // A regular file (or new name): atomic replacement, a partial file and --resume are possible.
  bool regular() const { return file_->target().kind == OutputTarget::Kind::regular; }
  // "-" (or /dev/stdout): the results go to stdout.
  bool to_stdout() const { return file_->target().kind == OutputTarget::Kind::standard_output; }
  const std::string& format() const { return format_; }
  // The reporter that writes this file's format to it (names without Google Benchmark's
  // "/manual_time" suffix, see NameReporter), telling `listeners` what it writes.
  std::unique_ptr<benchmark::BenchmarkReporter> make_reporter(NameReporter::Listeners listeners = {}) const;
  // Completes the file (for a regular one: the rename onto the target); throws sph::Error when
  // any of it could not be written, and an earlier file at the target is then left as it was.
  void commit();
  // Writes `document` instead of what the reporter wrote (a resumed sweep's merged results).
  void commit(const nlohmann::json& document);

 private:
  std::filesystem::path path_;
  std::string format_;
  std::unique_ptr<OutputFile> file_;
  std::filesystem::path lock_path_;
  int lock_fd_ = -1;
};

}  // namespace sph::bench
