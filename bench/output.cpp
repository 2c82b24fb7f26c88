#include "bench/output.hpp"

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sstream>
#include <sys/file.h>
#include <sys/stat.h>
#include <system_error>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"
#include "core/backend.hpp"

namespace sph::bench {

namespace fs = std::filesystem;

namespace {

// The temporary file to remove and the lock file to release if the process ends before
// commit(). Fixed buffers, because the signal handler may only make async-signal-safe calls
// (unlink) and read plain memory.
char pending_temp[4096] = {};
char pending_lock[4096] = {};

void remove_pending_files() {
  if (pending_temp[0] != '\0') ::unlink(pending_temp);
  if (pending_lock[0] != '\0') ::unlink(pending_lock);
}

extern "C" void remove_on_signal(int sig) {
  remove_pending_files();
  std::signal(sig, SIG_DFL);  // then die of the same signal, so the parent sees what happened
  std::raise(sig);
}

bool copy_path(char (&into)[4096], const fs::path& path) {
  if (path.native().size() >= sizeof into) return false;
  std::strcpy(into, path.c_str());
  return true;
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
  std::atexit(remove_pending_files);  // Google Benchmark calls exit(1) on some errors
  // Every signal whose default action ends the process (SIGPIPE: `sph-bench ... | head`), but
  // SIGKILL, which cannot be caught: after it the hidden temporary file stays behind. A signal
  // ignored when the process started stays ignored (nohup; `trap '' XFSZ`, under which a file
  // size limit is a write error, reported as such, rather than a signal).
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE, SIGALRM, SIGUSR1, SIGUSR2, SIGXCPU, SIGXFSZ, SIGABRT,
                  SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGSYS}) {
    struct sigaction before {};
    if (::sigaction(sig, nullptr, &before) == 0 && before.sa_handler == SIG_IGN) continue;
    struct sigaction action {};
    action.sa_handler = remove_on_signal;
    sigemptyset(&action.sa_mask);
    ::sigaction(sig, &action, nullptr);
  }
}

// The lock file of a results file: ".NAME.lock" beside it, or a shorter name derived from NAME
// where that would exceed the file system's name limit.
fs::path lock_path_for(const fs::path& target) {
  const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  const std::string name = cat(".", target.filename().string(), ".lock");
  const long name_max = ::pathconf(dir.c_str(), _PC_NAME_MAX);
  if (name_max <= 0 || static_cast<long>(name.size()) <= name_max) return dir / name;
  const std::string full = target.filename().string();
  return dir / cat(".sph-lock-", std::hex, fnv1a64(full.data(), full.size()));
}

// Takes the lock; returns its descriptor. The file is unlinked by its holder when done, so after
// locking, the name must still lead to the file locked (else another sweep's lock replaced it:
// try again).
int take_lock(const fs::path& lock, const fs::path& results) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw Error(cat("cannot create the lock file '", lock.string(), "': ", std::strerror(errno)));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      char holder[32] = {};
      const ssize_t n = ::pread(fd, holder, sizeof holder - 1, 0);
      ::close(fd);
      if (err != EWOULDBLOCK) throw Error(cat("cannot lock '", lock.string(), "': ", std::strerror(err)));
      std::string pid;
      if (n > 0) pid.assign(holder, static_cast<std::size_t>(n));
      while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
      std::string who = "another sph-bench";
      if (!pid.empty()) who += " (process " + pid + ")";
      throw Error(cat("'", results.string(), "' is being written by ", who,
                      ": wait for it to finish, or give another --benchmark_out"));
    }
    struct stat held {}, named {};
    if (::fstat(fd, &held) == 0 && ::stat(lock.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev) {
      const std::string pid = cat(::getpid(), "\n");
      if (::ftruncate(fd, 0) == 0) {
        const ssize_t written = ::pwrite(fd, pid.data(), pid.size(), 0);
        (void)written;  // the pid only improves the other sweep's message
      }
      return fd;
    }
    ::close(fd);
  }
  throw Error(cat("cannot take the lock '", lock.string(), "': it keeps being replaced"));
}

}  // namespace

void stop_after_current_on_sigint() {
  struct sigaction before {};
  if (::sigaction(SIGINT, nullptr, &before) == 0 && before.sa_handler == SIG_IGN) return;  // started ignored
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
  const OutputTarget target = resolve_output(path_);
  install_cleanup();
  if (target.kind == OutputTarget::Kind::regular) {
    // The folder first (the lock lives there), then the lock, then the temporary file: a second
    // sweep writing the same file stops before touching anything.
    const fs::path dir = target.target.parent_path().empty() ? fs::path(".") : target.target.parent_path();
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw Error(cat("cannot create the folder '", dir.string(), "' for '", path_.string(), "': ", ec.message()));
    lock_path_ = lock_path_for(target.target);
    if (!copy_path(pending_lock, lock_path_))
      throw InvalidInput(cat("--benchmark_out: the path '", path_.string(), "' is too long"));
    try {
      lock_fd_ = take_lock(lock_path_, path_);
    } catch (...) {
      pending_lock[0] = '\0';
      throw;
    }
    // A sweep killed outright (SIGKILL) could not remove its temporary files: the next run does.
    remove_stale_temporaries(target.target);
  }
  file_ = std::make_unique<OutputFile>(path_);
  if (!file_->temp_path().empty() && !copy_path(pending_temp, file_->temp_path()))
    throw InvalidInput(cat("--benchmark_out: the path '", path_.string(), "' is too long"));
}

ResultFile::~ResultFile() {
  file_.reset();  // removes the temporary file unless committed
  pending_temp[0] = '\0';
  if (lock_fd_ >= 0) {
    ::unlink(lock_path_.c_str());  // while holding it: see take_lock
    ::close(lock_fd_);
  }
  pending_lock[0] = '\0';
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
  return std::make_unique<NameReporter>(std::move(inner), std::move(listeners), &file_->stream());
}

void ResultFile::commit() {
  file_->commit();
  pending_temp[0] = '\0';
}

void ResultFile::commit(const nlohmann::json& document) {
  file_->restart();
  file_->stream() << document.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
  commit();
}

NameReporter::NameReporter(std::unique_ptr<benchmark::BenchmarkReporter> inner, Listeners listeners, std::ostream* stream)
    : inner_(std::move(inner)), listeners_(std::move(listeners)), stream_(stream) {}

bool NameReporter::ReportContext(const Context& context) {
  // Google Benchmark sets the streams on this object; the inner reporter writes to the same,
  // or to the stream given.
  inner_->SetOutputStream(stream_ ? stream_ : &GetOutputStream());
  inner_->SetErrorStream(stream_ ? stream_ : &GetErrorStream());
  if (listeners_.context) listeners_.context(context);
  return inner_->ReportContext(context);
}

void NameReporter::ReportRuns(const std::vector<Run>& runs) {
  if (runs.empty()) return;
  std::vector<Run> renamed = runs;
  for (auto& r : renamed) {
    r.run_name.time_type.clear();
    // Google Benchmark's coefficient of variation divides the standard deviation by the mean,
    // so a counter that is 0 in every repetition (non_finite, started_outside) gets 0/0, which
    // its JSON writer prints as a bare NaN and no JSON reader accepts. No variation is a cv of 0.
    if (r.run_type == Run::RT_Aggregate && r.aggregate_name == "cv")
      for (auto& [key, counter] : r.counters)
        if (!std::isfinite(counter.value)) counter.value = 0.0;
  }
  const std::string name = renamed.front().run_name.str();
  // A case skipped after Ctrl-C never ran: no entry (with interleaved repetitions, an entry
  // that lost some of its repetitions to the interruption goes too, aggregates and all; it is
  // run again on resume).
  for (const auto& r : runs)
    if (r.error_occurred && r.error_message == kNotRunInterrupted) {
      dropped_ = name;
      if (!pending_.empty() && pending_.front().run_name.str() == name) pending_.clear();
      return;
    }
  if (name == dropped_) return;
  inner_->ReportRuns(renamed);
  if (!listeners_.entry) return;
  // Google Benchmark reports an entry's repetitions, then, in a second call, their aggregates.
  // They are handed on together: after the aggregates, or at once when none will follow (as its
  // statistics do: aggregates need more than one repetition and two runs without an error). Should
  // that guess be wrong, the next entry or the end hands the pending runs on.
  if (!pending_.empty() && pending_.front().run_name.str() != name) hand_on_pending();
  pending_.insert(pending_.end(), renamed.begin(), renamed.end());
  const bool aggregates = std::any_of(renamed.begin(), renamed.end(), [](const Run& r) { return r.run_type == Run::RT_Aggregate; });
  const auto valid = std::count_if(renamed.begin(), renamed.end(), [](const Run& r) { return !r.error_occurred; });
  if (aggregates || !(renamed.front().repetitions > 1 && valid >= 2)) hand_on_pending();
}

void NameReporter::hand_on_pending() {
  if (pending_.empty()) return;
  std::vector<Run> entry;
  entry.swap(pending_);
  listeners_.entry(entry);
}

void NameReporter::Finalize() {
  if (listeners_.entry) hand_on_pending();
  inner_->Finalize();
}

}  // namespace sph::bench
