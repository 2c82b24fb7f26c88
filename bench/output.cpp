#include "bench/output.hpp"

#include <csignal>
#include <cstdlib>
#include <cstring>
#include <random>
#include <system_error>
#include <unistd.h>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"

namespace sph::bench {

namespace fs = std::filesystem;

namespace {

// The temporary file to remove if the process ends before commit(). A fixed buffer, because the
// signal handler may only make async-signal-safe calls (unlink) and read plain memory.
char pending_temp[4096] = {};

void remove_pending_temp() {
  if (pending_temp[0] != '\0') ::unlink(pending_temp);
}

extern "C" void remove_on_signal(int sig) {
  remove_pending_temp();
  std::signal(sig, SIG_DFL);  // then die of the same signal, so the parent sees what happened
  std::raise(sig);
}

void install_cleanup() {
  static bool installed = false;
  if (installed) return;
  installed = true;
  std::atexit(remove_pending_temp);  // Google Benchmark calls exit(1) on some errors
  // Every signal whose default action ends the process (SIGPIPE: `sph-bench ... | head`), but
  // SIGKILL, which cannot be caught: after it the hidden temporary file stays behind.
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE, SIGALRM, SIGUSR1, SIGUSR2, SIGXCPU, SIGXFSZ, SIGABRT,
                  SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGSYS}) {
    struct sigaction action {};
    action.sa_handler = remove_on_signal;
    sigemptyset(&action.sa_mask);
    ::sigaction(sig, &action, nullptr);
  }
}

}  // namespace

ResultFile::ResultFile(fs::path path, std::string format) : path_(std::move(path)), format_(std::move(format)) {
  if (format_ != "json" && format_ != "csv" && format_ != "console")
    throw InvalidInput(cat("--benchmark_out_format: unknown format '", format_, "' (known: json, csv, console)"));
  check_writable(path_);
  const fs::path dir = path_.parent_path().empty() ? fs::path(".") : path_.parent_path();
  std::random_device rd;
  temp_ = dir / cat(".", path_.filename().string(), ".tmp-", ::getpid(), "-", rd());
  if (temp_.native().size() >= sizeof pending_temp)
    throw InvalidInput(cat("--benchmark_out: the path '", path_.string(), "' is too long"));
  install_cleanup();
  std::strcpy(pending_temp, temp_.c_str());
}

ResultFile::~ResultFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
  pending_temp[0] = '\0';
}

std::unique_ptr<benchmark::BenchmarkReporter> ResultFile::make_reporter() const {
  std::unique_ptr<benchmark::BenchmarkReporter> inner;
  if (format_ == "json")
    inner = std::make_unique<benchmark::JSONReporter>();
  else if (format_ == "csv") {
    // Deprecated upstream but still Google Benchmark's own --benchmark_out_format=csv in 1.7.1.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
    inner = std::make_unique<benchmark::CSVReporter>();
#pragma GCC diagnostic pop
  }
  else
    inner = std::make_unique<benchmark::ConsoleReporter>(benchmark::ConsoleReporter::OO_None);
  return std::make_unique<NameReporter>(std::move(inner));
}

void ResultFile::commit() {
  std::error_code ec;
  if (!fs::exists(temp_, ec))
    throw Error(cat("Google Benchmark did not write '", temp_.string(), "' (the results for '", path_.string(), "')"));
  fs::rename(temp_, path_, ec);
  if (ec) throw Error(cat("cannot rename '", temp_.string(), "' to '", path_.string(), "': ", ec.message()));
  committed_ = true;
  pending_temp[0] = '\0';
}

NameReporter::NameReporter(std::unique_ptr<benchmark::BenchmarkReporter> inner) : inner_(std::move(inner)) {}

bool NameReporter::ReportContext(const Context& context) {
  // Google Benchmark sets the streams on this object; the inner reporter writes to the same.
  inner_->SetOutputStream(&GetOutputStream());
  inner_->SetErrorStream(&GetErrorStream());
  return inner_->ReportContext(context);
}

void NameReporter::ReportRuns(const std::vector<Run>& runs) {
  std::vector<Run> renamed = runs;
  for (auto& r : renamed) r.run_name.time_type.clear();
  inner_->ReportRuns(renamed);
}

void NameReporter::Finalize() { inner_->Finalize(); }

}  // namespace sph::bench
