// sph run: one simulation (a SimulationRun, studies/run.hpp), a summary on stdout, optional JSON,
// CSV and VTK outputs.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numeric>
#include <optional>
#include <iostream>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "cli/progress.hpp"
#include "cli/simulation_options.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"
#include "core/metrics.hpp"
#include "core/parse.hpp"
#include "core/profiled_backend.hpp"
#include "studies/run.hpp"

namespace sph::cli {

namespace {

void print_profile(std::FILE* out, const PassProfile& p) {
  if (!p.unavailable.empty()) {
    std::fprintf(out, "passes    unavailable: %s\n", p.unavailable.c_str());
    return;
  }
  if (p.steps <= 0 || p.device_seconds <= 0.0) return;
  const double per_step = 1e3 / p.steps;
  std::fprintf(out, "passes    device time per step (a timestamp before and after every pass):\n");
  for (const auto& t : p.passes)
    std::fprintf(out, "          %-20s %10.4f ms %6.1f %%\n", t.pass.c_str(), t.device_seconds * per_step,
                100.0 * t.device_seconds / p.device_seconds);
  std::fprintf(out, "          %-20s %10.4f ms %6.1f %%  (barriers, idle, timestamps)\n", "gap",
              p.gap_seconds() * per_step, 100.0 * p.gap_seconds() / p.device_seconds);
  std::fprintf(out, "          %-20s %10.4f ms\n", "step (profiled)", p.device_seconds * per_step);
}

class RunCommand : public Subcommand {
 public:
  CLI::App* setup(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("run", "Run one simulation and print a summary");
    sim_.add_to(*sub);
    sub->add_option("--steps", steps_text_, "number of steps (default 1000)");
    sub->add_option("--check-every", check_text_,
                    "read the state back and run the blow-up detector every K steps (default: at the end)");
    sub->add_option("--json", json_path_, "write the summary as JSON");
    sub->add_option("--dump", csv_path_, "write the final particles as CSV");
    sub->add_option("--vtk", vtk_path_, "write the final particles as legacy VTK (ParaView)");
    sub->add_option("--series", series_dir_,
                    "a time series in this folder (created if missing): particles_<step>.csv and .vtp every "
                    "--dump-every steps from step 0, and particles.pvd, which ParaView opens as one animation");
    sub->add_option("--dump-every", dump_every_text_, "steps between the files of --series (default: 100)");
    sub->add_option("--profile", profile_,
                    "passes: run the steps with a device timestamp around every pass and print each pass's time "
                    "per step and the idle gap (perturbs the timing a little); none (default)")
        ->check(CLI::IsMember({"none", "passes"}));
    sub->add_flag("--progress", progress_,
                  "progress on stderr (steps, steps/s, time left, at most once a second) also when stderr is not a "
                  "terminal; on a terminal it is on anyway");
    return sub;
  }

  int run() override {
    const std::int64_t steps = parse_positive_count(steps_text_, "step count");
    std::int64_t every = check_text_.empty() ? steps : parse_positive_count(check_text_, "--check-every");
    if (!dump_every_text_.empty() && series_dir_.empty()) throw InvalidInput("--dump-every needs --series DIR");
    const std::int64_t dump_every = dump_every_text_.empty() ? 100 : parse_positive_count(dump_every_text_, "--dump-every");
    // The series is written where the state is read back: the checks then come at least as
    // often as the files, at every multiple of both cadences.
    if (!series_dir_.empty()) every = std::gcd(every, dump_every);
    checked_series_dir(series_dir_);
    // Outputs are checked before anything runs; one of them may be stdout ("-"), and then the
    // summary goes to stderr so that stdout carries that output alone.
    int to_stdout = 0;
    for (const auto* path : {&json_path_, &csv_path_, &vtk_path_})
      if (!path->empty()) to_stdout += is_standard_output(*path) ? 1 : 0;
    if (to_stdout > 1) throw InvalidInput("only one of --json, --dump and --vtk can be stdout ('-')");
    std::FILE* const summary = to_stdout > 0 ? stderr : stdout;

    Scene built = sim_.build();
    const Tuning tuning = sim_.tuning_map();
    const bool profiling = profile_ == "passes";
    ValidationCounter messages(sim_.validate, "sph run: ");
    std::unique_ptr<Backend> backend = sim_.make_backend();
    ProfiledBackend* profiled = nullptr;
    if (profiling) {
      auto wrapper = std::make_unique<ProfiledBackend>(std::move(backend));
      profiled = wrapper.get();
      backend = std::move(wrapper);
    }
    // Loads the scene and checks its initial state. The checks run at the default detector limits.
    studies::SimulationRun run(*backend, std::move(built), {}, tuning);
    const Scene& scene = run.scene();
    const SimParams& p = scene.config.params();
    // The metrics of the state checked last (the run keeps none for a state with non-finite
    // values, whose counts the summary still prints).
    const auto checked_metrics = [&] { return run.metrics() ? *run.metrics() : compute_metrics(scene.config, run.state()); };

    const Metrics initial = checked_metrics();
    Metrics final_metrics = initial;
    std::optional<SeriesWriter> series;
    if (!series_dir_.empty()) series.emplace(series_dir_, p.dt);
    if (series) series->write(0, scene.initial);
    // Progress splits the run into batches of about a quarter second (a batch boundary costs a
    // wait for the device, microseconds against a quarter second); without it one batch does.
    const bool terminal = isatty(STDERR_FILENO) == 1;
    std::optional<ProgressLine> progress;
    StepObserver observer;
    if (terminal || progress_) {
      progress.emplace(stderr, steps, terminal);
      observer.batch_limit = [&] { return progress->batch_limit(); };
      observer.after_batch = [&](std::int64_t done) { progress->update(done); };
    }
    // Between checks one batch does, as large as Backend::step takes (the studies' runs batch
    // finer, for their samples).
    run.set_batching(kMaxBatchSteps, progress ? &observer : nullptr);
    run.run_to(steps, every, [&](std::int64_t done) {
      if (series && (done % dump_every == 0 || done == steps)) series->write(done, run.state());
      final_metrics = checked_metrics();
    });
    if (progress) progress->finish();
    const BatchTiming& total = run.timing();
    const ParticleState& state = run.state();
    const StabilityVerdict& verdict = run.verdict();
    const DeviceInfo dev = backend->device();
    const NeighborMode active_mode = backend->active_neighbor_mode();
    const std::optional<PassProfile> profile =
        profiled ? std::optional<PassProfile>(profiled->passes()) : std::nullopt;
    profiled = nullptr;
    backend.reset();  // torn down before the messages are counted: its messages count too
    const double steps_per_s = total.device_seconds > 0 ? static_cast<double>(total.steps) / total.device_seconds : 0.0;

    std::fprintf(summary, "backend   %s: %s (%s%s)\n", dev.api.c_str(), dev.device.c_str(), dev.driver.c_str(),
                 dev.software ? ", software: CPU numbers" : "");
    std::fprintf(summary, "scene     %s, preset %s, %dD, N = %lld, spacing %.6g, h %.6g, dt %.6g, neighbour %s, wg %u\n",
                 scene.name.c_str(), std::string(to_string(scene.preset)).c_str(), p.dimension,
                 static_cast<long long>(p.particles), scene.spacing, p.h, p.dt,
                 std::string(to_string(active_mode)).c_str(), p.workgroup_size);
    if (!tuning.empty()) std::fprintf(summary, "tuning    %s\n", to_string(tuning).c_str());
    std::fprintf(summary, "steps     %lld in %.4f s (%s%s): %.2f steps/s, %.4g particle-updates/s, cpu %.2f us/step\n",
                 static_cast<long long>(total.steps), total.device_seconds, std::string(to_string(total.source)).c_str(),
                 profile ? ", profiled" : "", steps_per_s, steps_per_s * static_cast<double>(p.particles),
                 total.steps > 0 ? total.cpu_seconds / static_cast<double>(total.steps) * 1e6 : 0.0);
    if (profile) print_profile(summary, *profile);
    std::fprintf(summary, "density   mean dev %.3f %%, max dev %.3f %% (rho0 %.6g)\n", final_metrics.density_dev_mean_pct,
                 final_metrics.density_dev_max_pct, p.rest_density);
    // The paper's 3D kernel constants are not normalised in 2D: the initial lattice already sums to
    // about 12.5 rho0 and the fluid settles denser still, so deviations of thousands of per cent are
    // that model's state, not a failure.
    if (p.kernels == KernelNormalization::mueller_3d && p.dimension == 2)
      std::fprintf(summary, "          expected for this model: its 3D kernel constants in 2D make even the initial "
                            "lattice about 12.5 rho0 and it settles as a compressed gas (README, \"paper\"); the "
                            "checks below judge stability\n");
    std::fprintf(summary, "energy    kinetic %.6g, potential %.6g, internal %.6g, total %.6g (initial %.6g)\n",
                 final_metrics.kinetic_energy, final_metrics.potential_energy, final_metrics.internal_energy,
                 final_metrics.total_energy, initial.total_energy);
    std::fprintf(summary, "momentum  (%.6g, %.6g, %.6g); surge front %.6g; max speed %.6g (%.3f h/step)\n",
                 final_metrics.momentum.x, final_metrics.momentum.y, final_metrics.momentum.z,
                 final_metrics.surge_front, final_metrics.max_speed, final_metrics.max_step_move_h);
    std::fprintf(summary, "checks    non-finite %lld, outside box %lld; %s\n",
                 static_cast<long long>(final_metrics.non_finite), static_cast<long long>(final_metrics.outside_box),
                 verdict.stable ? "stable" : ("UNSTABLE: " + verdict.message).c_str());
    if (verdict.started_outside > 0)
      std::fprintf(summary, "          %lld particles started outside the box (judged apart), %lld of them non-finite now\n",
                   static_cast<long long>(verdict.started_outside),
                   static_cast<long long>(verdict.started_outside_non_finite));

    if (!json_path_.empty()) {
      nlohmann::json j;
      j["scene"] = scene.name;
      j["preset"] = to_string(scene.preset);
      j["spacing"] = scene.spacing;
      j["config"] = to_json(p);
      j["device"] = to_json(dev);
      j["neighbor_active"] = to_string(active_mode);
      j["timing"] = {{"steps", total.steps},
                     {"device_seconds", total.device_seconds},
                     {"cpu_seconds", total.cpu_seconds},
                     {"wall_seconds", total.wall_seconds},
                     {"source", to_string(total.source)},
                     {"steps_per_s", steps_per_s}};
      j["tuning"] = tuning;
      if (profile) j["profile"] = to_json(*profile);
      j["metrics_initial"] = to_json(initial);
      j["metrics_final"] = to_json(final_metrics);
      j["stability"] = to_json(verdict);
      j["git_commit"] = git_commit();
      j["build_type"] = build_type();
      write_json_atomically(json_path_, j);
    }
    if (!csv_path_.empty()) write_csv(csv_path_, state);
    if (!vtk_path_.empty()) write_vtk(vtk_path_, state);
    messages.check();
    return verdict.stable ? 0 : 3;
  }

 private:
  SimulationOptions sim_;
  std::string steps_text_ = "1000";
  std::string check_text_;
  std::string profile_ = "none";
  bool progress_ = false;
  std::string json_path_, csv_path_, vtk_path_;
  std::string series_dir_, dump_every_text_;
};

}  // namespace

std::unique_ptr<Subcommand> make_run_command() { return std::make_unique<RunCommand>(); }

}  // namespace sph::cli
