// sph-bench: the paper's studies (Table I's particle-count sweep, Fig. 1's work-group sweep) and
// any other sweep, on every backend, as Google Benchmark benchmarks. See bench/README.md.
#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <iostream>
#include <map>
#include <new>
#include <sstream>

#include <CLI/CLI.hpp>
#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include "bench/arguments.hpp"
#include "bench/output.hpp"
#include "bench/partial.hpp"
#include "bench/runner.hpp"
#include "bench/study.hpp"
#include "bench/summary.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"
#include "core/parse.hpp"

namespace {

using namespace sph;
using namespace sph::bench;

constexpr const char* kPassThroughHelp = R"(
Google Benchmark's flags pass through (e.g. --benchmark_repetitions=5, --benchmark_min_time=2,
--benchmark_enable_random_interleaving=true). sph-bench applies four of them itself, with the same
meaning: --benchmark_out=PATH (written atomically: a temporary file renamed at the end, so a failed
or interrupted run leaves no partial file), --benchmark_out_format=json|csv|console,
--benchmark_filter=REGEX (on the names below; a leading '-' negates) and --benchmark_list_tests.
--benchmark_out=- writes to stdout (the table then goes to stderr); a character device or a FIFO
is written straight through; folders are created. With --benchmark_out=NAME (JSON, a file), every
finished benchmark is also kept in NAME.partial until the whole sweep is written; after a crash or
Ctrl-C (which finishes the benchmark running, then stops: exit code 130) the same command with
--resume runs only what is missing, and the results file is then the one an uninterrupted sweep
writes, entry for entry. Two sweeps cannot write one file at once: the second is refused.

Exit codes: 0 every benchmark has a timing, or an error entry for a configuration this device does
not support (a work-group size over its limit, N over its memory, frame mode without drawing);
1 a benchmark failed (it blew up, the device was lost or hung, or --validate saw a message, also
outside a benchmark), after every result is written, or the results could not be written;
2 an invalid request (a flag, a value, a scene file); 130 Ctrl-C.

Names: backend/scene/neighbour/n:N/wg:W/mode:M, then /key:value for each setting of a --variant.
Time = device time per step (manual time).
With no study flags: the paper's two studies (Table I: N = 5000..60000 at wg 128; Fig. 1:
wg = 16..1024 at N = 20000), paper preset, dam_break, compute and frame mode, on every GPU-API
backend with a device here.

Google Benchmark's own help:
)";

std::vector<std::string> registered_backends() {
  std::vector<std::string> names;
  for (const auto& f : BackendRegistry::instance().all()) names.push_back(f.name);
  return names;
}

std::map<std::string, std::vector<TuningKey>> tuning_keys() {
  std::map<std::string, std::vector<TuningKey>> keys;
  for (const auto& f : BackendRegistry::instance().all()) keys[f.name] = f.tuning;
  return keys;
}

std::vector<std::string> backends_with_device() {
  std::vector<std::string> names;
  for (const auto& f : BackendRegistry::instance().all()) {
    try {
      if (!f.enumerate().empty()) names.push_back(f.name);
    } catch (const std::exception&) {
      // No driver, no device: not present here.
    }
  }
  return names;
}

struct Flags {
  StudyOptions study;
  std::string device;
  bool validate = false;
  double batch_ms = 20.0;
  std::string settle_ms = "auto";
  bool calibration = false;
  bool resume = false;
  std::string profile = "none";
};

// The exit code after Ctrl-C stopped the sweep (128 + SIGINT, as a shell reports it).
constexpr int kExitInterrupted = 130;

void add_flags(CLI::App& app, Flags& f) {
  auto optional = [&](const char* names, std::optional<std::string>& into, const char* help) {
    app.add_option_function<std::string>(names, [&into](const std::string& v) { into = v; }, help);
  };
  optional("--sweep", f.study.sweep, "paper (default: Table I and Fig. 1) | particles | workgroup");
  optional("-b,--backends,--backend", f.study.backends,
           "comma list of cpu, vulkan, opengl (default: every GPU-API backend with a device)");
  optional("-s,--scene", f.study.scene, "built-in scene or .json scene file (default dam_break)");
  optional("-p,--preset", f.study.preset, "paper (default) | physical");
  optional("-n,--particles,--counts", f.study.counts,
           "particle counts: 5000,10000 or ranges 1e4:1e6:x2, 1000:5000:+1000 (particles sweep "
           "default: Table I's; workgroup sweep default: 20000)");
  optional("--wg,--workgroup-size", f.study.workgroups,
           "work-group sizes, a count list (particles sweep default 128; workgroup sweep default 16,...,1024)");
  optional("--mode", f.study.modes, "compute and/or frame, comma list (default compute,frame)");
  optional("--neighbour,--neighbor", f.study.neighbours,
           "brute, brute_tiled, grid, auto: comma list (default: the preset's, brute)");
  app.add_option("--set", f.study.overrides, "parameter override key=value, repeatable (see `sph scenes`)");
  app.add_option("--variant", f.study.variants,
                 "key=value[,key=value...], repeatable: also measure every case with these settings, beside the "
                 "baseline (names end in /key:value). Keys: a backend's tuning keys (listed below; such a variant "
                 "runs on the backends that have them) or --set keys (every backend)");
  app.add_option("--profile", f.profile,
                 "passes: after each timing, as many steps again with a device timestamp around every pass; "
                 "counters pass_ms/<pass>, gap_ms, profiled_ms_per_step (ms per step). none (default)")
      ->check(CLI::IsMember({"none", "passes"}));
  app.add_option("--device", f.device, "device index or name substring, for every backend (default: the best)");
  app.add_flag("--validate", f.validate,
               "Vulkan validation layer with synchronization validation, GL KHR_debug; any message "
               "turns that entry into an error (timings are not representative then)");
  app.add_option("--batch-ms", f.batch_ms, "a timed batch lasts at least this long on the device (default 20)")
      ->check(CLI::Validator([](std::string& text) { return decimal_error(text, 0.001, 60000.0); },
                             decimal_range(0.001, 60000.0)));
  app.add_option("--settle-ms", f.settle_ms,
                 "before each timed region that follows host work, keep the device busy (untimed) for at least this "
                 "many ms of device time and until its batch time stops falling: a GPU's clock drops while it idles "
                 "and comes back only under sustained load. auto (default): 1000 on a hardware device, 0 on a "
                 "software driver; 0: off")
      ->check(CLI::Validator(
          [](std::string& text) { return text == "auto" ? std::string() : decimal_error(text, 0.0, 600000.0); },
          "auto|" + decimal_range(0.0, 600000.0)));
  app.add_flag("--calibration", f.calibration,
               std::string("first run ") + kCalibrationName +
                   ": a fixed CPU workload whose steps/s normalises software-driver (CPU) numbers");
  app.add_flag("--resume", f.resume,
               "continue the sweep whose finished benchmarks --benchmark_out's NAME.partial holds (after a "
               "crash or Ctrl-C): only the missing ones run, the results file then holds all");
}

int run(int argc, char** argv) {
  const std::vector<std::string> args(argv, argv + argc);
  const Arguments a = split_arguments(args, [](const char* name) -> std::optional<std::string> {
    const char* v = std::getenv(name);
    return v ? std::optional<std::string>(v) : std::nullopt;
  });

  CLI::App app{"sph-bench: the SPH step timed on every backend (Google Benchmark)", "sph-bench"};
  app.set_help_flag();  // help is ours and Google Benchmark's together, printed below
  // Listed in the help; split_arguments() finds it before CLI11 parses anything.
  app.add_flag("--version")->description("print the version, git commit and build type, and exit");
  Flags flags;
  add_flags(app, flags);
  if (a.version && !a.help) {
    std::cout << version_line("sph-bench") << '\n';
    finish_standard_output();
    return 0;
  }
  if (a.help) {
    std::cout << app.help() << "\nBackend tuning keys (--variant; experiments that isolate where time goes):\n";
    for (const auto& f : BackendRegistry::instance().all())
      for (const auto& k : f.tuning) {
        std::string values;
        for (const auto& v : k.values) values += (values.empty() ? "" : "|") + v;
        if (values.empty()) values = cat(k.min, "..", k.max, " (default ", k.fallback, ")");
        std::cout << "  " << f.name << ": " << k.name << "=" << values << "\n      " << k.help << '\n';
      }
    std::cout << kPassThroughHelp;
    benchmark::PrintDefaultHelp();
    finish_standard_output();
    return 0;
  }
  std::vector<const char*> ours;
  for (const auto& s : a.ours) ours.push_back(s.c_str());
  try {
    app.parse(static_cast<int>(ours.size()), ours.data());
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    if (const auto nl = what.find('\n'); nl != std::string::npos) what.resize(nl);
    throw InvalidInput(cat("usage error: ", what, " (see --help)"));
  }

  // Checked before anything runs: the output can be written, and the study is valid.
  if (flags.resume && a.out.empty())
    throw InvalidInput("--resume continues the sweep of a results file: give its --benchmark_out=PATH");
  if (flags.resume && a.out_format != "json")
    throw InvalidInput(cat("--resume needs --benchmark_out_format=json (the partial file is JSON), not ", a.out_format));
  if (flags.resume && resolve_output(a.out).kind != OutputTarget::Kind::regular)
    throw InvalidInput(cat("--resume continues the sweep of a results file: '", a.out, "' is not a file"));
  std::optional<ResultFile> out;
  if (!a.out.empty()) out.emplace(a.out, a.out_format);
  // Probing devices starts every API: only when the default backend set is asked for.
  Study study = plan_study(flags.study, registered_backends(),
                           flags.study.backends ? std::vector<std::string>{} : backends_with_device(), tuning_keys());
  const std::size_t planned = study.cases.size();
  study.cases = filter_cases(study.cases, a.filter);
  if (study.cases.empty())
    throw InvalidInput(cat("--benchmark_filter '", a.filter, "' matches none of the ", planned, " planned benchmarks"));
  if (a.list_tests) {
    if (flags.calibration) std::cout << kCalibrationName << '\n';
    for (const auto& c : study.cases) std::cout << c.name() << '\n';
    finish_standard_output();
    return 0;
  }

  // Finished entries go to NAME.partial as they finish (JSON results only); --resume takes the
  // ones an earlier run kept and runs the rest.
  const bool calibration_asked = flags.calibration;  // (flags.calibration turns off once it is resumed)
  SweepIdentity identity;
  if (flags.calibration) identity.planned.push_back(kCalibrationName);
  for (const auto& c : study.cases) identity.planned.push_back(c.name());
  identity.benchmark_flags.assign(a.benchmark.begin() + 1, a.benchmark.end());
  std::optional<PartialResults> partial;
  if (out && out->format() == "json" && out->regular()) partial.emplace(out->target(), identity, flags.resume);
  const std::size_t resumed = partial ? partial->resumed().size() : 0;
  if (partial && flags.resume)
    std::cerr << "sph-bench: resuming: " << resumed << " of " << identity.planned.size() << " benchmarks already done in "
              << partial->path().string() << '\n';
  if (resumed > 0) {
    std::vector<Case> rest;
    for (const auto& c : study.cases)
      if (!partial->resumed().count(c.name())) rest.push_back(c);
    study.cases = std::move(rest);
    if (flags.calibration && partial->resumed().count(kCalibrationName)) flags.calibration = false;
  }
  // Only the backends the (filtered) cases use are started.
  std::vector<std::string> used;
  for (const auto& b : study.backends)
    for (const auto& c : study.cases)
      if (c.backend == b) {
        used.push_back(b);
        break;
      }
  study.backends = used;

  // Google Benchmark gets its pass-through flags; the results file is written by our reporter
  // (ResultFile), Google Benchmark's own is discarded.
  std::vector<std::string> gb = a.benchmark;
  gb.push_back(cat("--benchmark_out=", out ? kDiscardedOutput : ""));
  gb.push_back("--benchmark_list_tests=false");
  std::vector<char*> gb_argv;
  for (auto& s : gb) gb_argv.push_back(s.data());
  int gb_argc = static_cast<int>(gb_argv.size());
  // Microseconds suit a step (tens of them on a big GPU, seconds on a software driver);
  // --benchmark_time_unit, applied by Initialize, still wins.
  benchmark::SetDefaultTimeUnit(benchmark::kMicrosecond);
  // Google Benchmark explains a malformed value on std::cerr; that sentence joins our one line.
  std::ostringstream complaint;
  std::streambuf* const cerr_buffer = std::cerr.rdbuf(complaint.rdbuf());
  benchmark::Initialize(&gb_argc, gb_argv.data());
  std::cerr.rdbuf(cerr_buffer);
  if (gb_argc > 1) {
    std::string unknown;
    for (int i = 1; i < gb_argc; ++i) unknown += cat(i > 1 ? " " : "", gb_argv[static_cast<std::size_t>(i)]);
    std::string why = complaint.str();
    while (!why.empty() && std::isspace(static_cast<unsigned char>(why.back()))) why.pop_back();
    std::replace(why.begin(), why.end(), '\n', ' ');
    throw InvalidInput(cat("usage error: unknown or malformed Google Benchmark flag: ", unknown,
                           why.empty() ? "" : " (" + why + ")", " (see --help)"));
  }
  std::cerr << complaint.str();

  BackendOptions options;
  options.validate = flags.validate;
  options.device_selector = flags.device;
  RunSettings settings;
  settings.batch_target_seconds = flags.batch_ms * 1e-3;
  settings.settle_seconds = flags.settle_ms == "auto" ? -1.0 : std::stod(flags.settle_ms) * 1e-3;
  settings.calibration = flags.calibration;
  settings.profile_passes = flags.profile == "passes";
  const std::size_t to_run = study.cases.size() + (flags.calibration ? 1 : 0);
  if (to_run == 0) {
    // Everything was done before: the results file is the partial file's entries.
    benchmark::Shutdown();
    out->commit(partial->document());
    partial->remove();
    std::cerr << "sph-bench: all " << resumed << " benchmarks were already done; results in " << out->path().string()
              << '\n';
    return 0;
  }
  StudyRunner runner(std::move(study), registry_backends(options), settings, std::cerr);
  for (const auto& [key, value] : runner.context()) benchmark::AddCustomContext(key, value);
  if (flags.calibration || calibration_asked)
    benchmark::AddCustomContext("calibration", std::string(kCalibrationName) + ": a fixed CPU workload (wall clock)");
  std::string command;
  for (const auto& s : args) command += (command.empty() ? "" : " ") + s;
  benchmark::AddCustomContext("command", command);
  runner.register_benchmarks();

  // The display's entries feed the summary lines printed at the end.
  std::vector<SummaryEntry> summary;
  NameReporter::Listeners shown;
  shown.entry = [&summary](const std::vector<benchmark::BenchmarkReporter::Run>& runs) {
    if (auto e = summary_entry(runs)) summary.push_back(std::move(*e));
  };
  std::unique_ptr<benchmark::BenchmarkReporter> display = std::make_unique<NameReporter>(
      std::unique_ptr<benchmark::BenchmarkReporter>(benchmark::CreateDefaultDisplayReporter()), std::move(shown));
  // With the results on stdout, the table goes to stderr.
  if (out && out->to_stdout()) display->SetOutputStream(&std::cerr);
  NameReporter::Listeners listeners;
  if (partial) {
    // The devices are known now: a resumed sweep must run on the earlier entries' devices.
    nlohmann::json sph_context = nlohmann::json::object();
    for (const auto& [key, value] : runner.context()) sph_context[key] = value;
    partial->set_context(sph_context);
    listeners.context = [&](const benchmark::BenchmarkReporter::Context& context) {
      partial->set_context(context_as_json(context));
    };
    listeners.entry = [&](const std::vector<benchmark::BenchmarkReporter::Run>& runs) {
      try {
        partial->add(runs.front().run_name.str(), runs_as_json(runs));
      } catch (const Error& e) {
        // The entry is still in Google Benchmark's file; only the partial copy is missing.
        std::cerr << "sph-bench: warning: not kept in " << partial->path().string() << ": " << e.what() << '\n';
      }
    };
  }
  std::unique_ptr<benchmark::BenchmarkReporter> file = out ? out->make_reporter(std::move(listeners)) : nullptr;
  // From here on, Ctrl-C finishes the benchmark that runs and stops the sweep.
  stop_after_current_on_sigint();
  benchmark::RunSpecifiedBenchmarks(display.get(), file.get(), ".");
  display.reset();
  file.reset();  // flushes nothing itself: Google Benchmark closed the file when it returned
  benchmark::Shutdown();

  if (interrupt_requested()) {
    // What is done stays in the partial file (every finished entry is there already); the
    // results file is left as it was, since the sweep is not complete.
    std::cerr << "sph-bench: interrupted after " << to_run - runner.skipped_by_interrupt() << " of " << to_run
              << " benchmarks";
    if (partial && partial->finished() > 0)
      std::cerr << "; " << partial->finished() << " finished kept in " << partial->path().string()
                << " (the same command with --resume runs the rest)";
    std::cerr << '\n';
    return kExitInterrupted;
  }
  // The backends go before the results are written: messages from their teardown count too.
  const std::size_t outside_messages = runner.close();
  if (out) {
    if (resumed > 0)
      out->commit(partial->document());
    else
      out->commit();
  }
  if (partial) partial->remove();

  for (const auto& line : summary_lines(runner.study().backends, summary))
    std::cerr << "sph-bench: " << line << (resumed > 0 ? " (this run's benchmarks only)" : "") << '\n';
  std::cerr << "sph-bench: " << to_run << " benchmarks";
  if (resumed > 0) std::cerr << " (and " << resumed << " resumed)";
  std::cerr << ", " << runner.error_entries() << " without a timing (see their error messages), in "
            << clock_text(runner.elapsed_seconds());
  if (out) std::cerr << "; results in " << out->path().string();
  std::cerr << '\n';
  finish_standard_output();
  if (outside_messages > 0)
    throw Error(cat(outside_messages, " validation/debug message(s) outside the benchmarks (printed above)"));
  if (runner.failed_entries() > 0)
    throw Error(cat(runner.failed_entries(), " benchmark(s) failed (see their error messages); every result is written"));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const sph::Error& e) {
    std::cerr << "sph-bench: " << (e.exit_code() == 2 && std::string(e.what()).rfind("usage error", 0) == 0 ? "" : "error: ")
              << e.what() << '\n';
    return e.exit_code();
  } catch (const std::bad_alloc&) {
    std::cerr << "sph-bench: error: out of host memory (an allocation failed)\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "sph-bench: internal error: " << e.what() << '\n';
    return 1;
  }
}
