#include "bench/output.hpp"

#include <csignal>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>
#include <system_error>
#include <unistd.h>

#include <nlohmann/json.hpp>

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

volatile std::sig_atomic_t interrupted = 0;

extern "C" void stop_after_current(int sig) {
  if (interrupted) {
    remove_on_signal(sig);  // the second Ctrl-C: now
    return;
  }
  interrupted = 1;
  static const char note[] =
      "\nsph-bench: interrupted: finishing the benchmark that runs now, then stopping (Ctrl-C again to stop at once)\n";
  ssize_t ignored = ::write(STDERR_FILENO, note, sizeof note - 1);
  (void)ignored;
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

void stop_after_current_on_sigint() {
  struct sigaction action {};
  action.sa_handler = stop_after_current;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, nullptr);
}

bool interrupt_requested() { return interrupted != 0; }

std::vector<nlohmann::json> runs_as_json(const std::vector<benchmark::BenchmarkReporter::Run>& runs) {
  // Google Benchmark's own JSON reporter writes the objects ("{...},\n{...}"), so every field is
  // spelled as in its files; a fresh reporter per call writes no leading comma.
  std::ostringstream text, errors;
  text << '[';
  benchmark::JSONReporter json;
  json.SetOutputStream(&text);
  json.SetErrorStream(&errors);
  json.ReportRuns(runs);
  text << ']';
  const nlohmann::json parsed = nlohmann::json::parse(text.str(), nullptr, false);
  if (parsed.is_discarded())
    throw Error(cat("Google Benchmark's JSON for '", runs.empty() ? std::string() : runs.front().benchmark_name(),
                    "' does not parse (a non-finite counter?)"));
  return parsed.get<std::vector<nlohmann::json>>();
}

nlohmann::json context_as_json(const benchmark::BenchmarkReporter::Context& context) {
  std::ostringstream text, errors;
  benchmark::JSONReporter json;
  json.SetOutputStream(&text);
  json.SetErrorStream(&errors);
  json.ReportContext(context);  // "{ "context": {...}, "benchmarks": [" : closed here
  text << "]}";
  const nlohmann::json parsed = nlohmann::json::parse(text.str(), nullptr, false);
  if (parsed.is_discarded() || !parsed.contains("context"))
    throw Error("Google Benchmark's JSON context does not parse");
  return parsed.at("context");
}

ResultFile::ResultFile(fs::path path, std::string format) : path_(std::move(path)), format_(std::move(format)) {
  if (format_ != "json" && format_ != "csv" && format_ != "console")
    throw InvalidInput(cat("--benchmark_out_format: unknown format '", format_, "' (known: json, csv, console)"));
  check_writable(path_);
  // A sweep killed outright (SIGKILL) could not remove its temporary files: the next run does.
  remove_stale_temporaries(path_);
  remove_stale_temporaries(path_.string() + ".partial");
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

std::unique_ptr<benchmark::BenchmarkReporter> ResultFile::make_reporter(NameReporter::Listeners listeners) const {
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
  return std::make_unique<NameReporter>(std::move(inner), std::move(listeners));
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

void ResultFile::commit(const nlohmann::json& document) {
  write_json_atomically(path_, document);
  committed_ = true;
  std::error_code ec;
  fs::remove(temp_, ec);
  pending_temp[0] = '\0';
}

NameReporter::NameReporter(std::unique_ptr<benchmark::BenchmarkReporter> inner, Listeners listeners)
    : inner_(std::move(inner)), listeners_(std::move(listeners)) {}

bool NameReporter::ReportContext(const Context& context) {
  // Google Benchmark sets the streams on this object; the inner reporter writes to the same.
  inner_->SetOutputStream(&GetOutputStream());
  inner_->SetErrorStream(&GetErrorStream());
  if (listeners_.context) listeners_.context(context);
  return inner_->ReportContext(context);
}

void NameReporter::ReportRuns(const std::vector<Run>& runs) {
  // A case skipped after Ctrl-C never ran: no entry (with interleaved repetitions, an entry
  // that lost some of its repetitions to the interruption goes too; it is run again on resume).
  for (const auto& r : runs)
    if (r.error_occurred && r.error_message == kNotRunInterrupted) return;
  std::vector<Run> renamed = runs;
  for (auto& r : renamed) r.run_name.time_type.clear();
  inner_->ReportRuns(renamed);
  if (listeners_.entry && !renamed.empty()) listeners_.entry(renamed);
}

void NameReporter::Finalize() { inner_->Finalize(); }

}  // namespace sph::bench
