#pragma once
// The results file, written atomically. Google Benchmark opens --benchmark_out itself and writes
// it as it goes, so a crash or Ctrl-C would leave half a JSON document. sph-bench hands Google
// Benchmark a hidden temporary name beside the target instead and renames it only once every
// case has run; on an error, an exit or a fatal signal the temporary file is removed, and an
// earlier file at the target stays untouched.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <benchmark/benchmark.h>

namespace sph::bench {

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
  // "/manual_time" suffix, see NameReporter).
  std::unique_ptr<benchmark::BenchmarkReporter> make_reporter() const;
  // Renames the temporary file onto the target; throws sph::Error when that fails.
  void commit();

 private:
  std::filesystem::path path_, temp_;
  std::string format_;
  bool committed_ = false;
};

// Forwards to another reporter with each run's name as sph-bench builds it: Google Benchmark
// appends "/manual_time" to benchmarks timed manually, which every one of ours is.
class NameReporter : public benchmark::BenchmarkReporter {
 public:
  explicit NameReporter(std::unique_ptr<benchmark::BenchmarkReporter> inner);
  bool ReportContext(const Context& context) override;
  void ReportRuns(const std::vector<Run>& runs) override;
  void Finalize() override;

 private:
  std::unique_ptr<benchmark::BenchmarkReporter> inner_;
};

}  // namespace sph::bench
