#pragma once
// The plumbing every application that runs simulations shares (sph, sph-bench, the studies and
// the tests): backends made by name, the process-wide backend message sink held for a scope, and
// progress lines on a stream. Batch timings sum with accumulate() (core/backend.hpp).
#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "core/backend.hpp"

namespace sph {

// Makes the backend of a name: the registry's factories with the command line's options
// (registry_backends), strict options in the tests, or a test's own backends.
using BackendMaker = std::function<std::unique_ptr<Backend>(const std::string& name)>;
BackendMaker registry_backends(const BackendOptions& options);

// Backend validation/debug messages (report_backend_message), collected while this object
// lives: construction installs the process-wide sink, destruction puts the default (stderr)
// back, so tear backends down before it. `echo`, when given, also sees each message as it
// arrives (under the collector's lock: messages from several threads do not interleave).
class MessageCollector {
 public:
  using Echo = std::function<void(const std::string& message)>;
  explicit MessageCollector(Echo echo = {});
  ~MessageCollector();
  MessageCollector(const MessageCollector&) = delete;
  MessageCollector& operator=(const MessageCollector&) = delete;

  std::vector<std::string> take();  // the messages since the last take()
  std::size_t count();              // every message so far, taken or not

 private:
  Echo echo_;
  std::mutex mutex_;
  std::vector<std::string> messages_;
  std::size_t count_ = 0;
};

// A duration as a clock reads: 75 s -> "1:15", 4000 s -> "1:06:40".
std::string clock_text(double seconds);

// The progress of a long job on `out` (stderr in the applications, a null stream in tests),
// one line at a time, each "<prefix>: <text>" and flushed.
class Progress {
 public:
  // `total`: the number of cases begin() counts.
  Progress(std::ostream& out, std::string prefix, std::size_t total = 0);
  void line(const std::string& text);
  // Case `name` starts: "[i/n] name  (elapsed 0:05, ~1:10 left)", the estimate being the mean
  // time of the cases begun so far times the cases left: crude, but said to be an estimate.
  void begin(const std::string& name);
  std::size_t started() const { return started_; }
  double elapsed_seconds() const;  // since the first begin()

 private:
  std::ostream& out_;
  std::string prefix_;
  std::size_t total_;
  std::size_t started_ = 0;
  std::optional<std::chrono::steady_clock::time_point> start_;
};

}  // namespace sph
