// sph render: a simulation drawn headless every K steps into PNG frames (and optionally a video
// through ffmpeg). Never opens a window: the offscreen draw of the backend (EGL / Vulkan without
// surfaces), so it runs on a server GPU or in CI.
#include <sys/wait.h>
#include <spawn.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <mutex>
#include <vector>

#include "cli/commands.hpp"
#include "cli/draw_options.hpp"
#include "cli/frame_overlay.hpp"
#include "cli/options.hpp"
#include "cli/png.hpp"
#include "cli/simulation_options.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"
#include "core/metrics.hpp"
#include "core/parse.hpp"

extern char** environ;

namespace sph::cli {

namespace {

// An executable on PATH, or empty.
std::filesystem::path find_on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return {};
  for (const std::string& dir : split(path, ':')) {
    if (dir.empty()) continue;
    const std::filesystem::path candidate = std::filesystem::path(dir) / program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

int run_process(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, args.front().c_str(), nullptr, nullptr, argv.data(), environ);
  if (spawned != 0) throw Error(cat("could not start ", args.front(), ": ", std::strerror(spawned)));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw Error(cat("waitpid for ", args.front(), " failed: ", std::strerror(errno)));
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

class RenderCommand : public Subcommand {
 public:
  CLI::App* setup(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand(
        "render", "Run a simulation headless and write the particles as PNG frames every K steps (no window)");
    sim_.backend = "vulkan";
    sim_.add_to(*sub);
    draw_.add_to(*sub, /*frames=*/true);
    sub->add_option("--frames", dir_, "directory for the PNG frames (created if missing)")->required();
    sub->add_option("--every", every_text_, "a frame every K steps (default 100); the initial state is frame 0");
    sub->add_option("--steps", steps_text_, "steps to run (default 1000)");
    sub->add_option("--prefix", prefix_, "file name prefix: PREFIXstep_000100.png");
    sub->add_option("--video", video_, "also encode the frames into this video (needs ffmpeg)");
    sub->add_option("--fps", fps_, "frames per second of the video")->capture_default_str()->check(decimal(0.0, 1000.0));
    sub->add_flag("--keep-going", keep_going_,
                  "go on drawing after the blow-up detector flags the run (exit code 3 all the same)");
    return sub;
  }

  int run() override {
    const std::int64_t steps = parse_positive_count(steps_text_, "step count");
    const std::int64_t every = parse_positive_count(every_text_, "--every");
    if (every > std::numeric_limits<int>::max()) throw InvalidInput("--every is too large");
    if (!(fps_ > 0.0) || !std::isfinite(fps_)) throw InvalidInput(cat("--fps must be positive (got ", fps_, ")"));
    if (prefix_.find('/') != std::string::npos) throw InvalidInput("--prefix must not contain '/'");
    draw_.validate();
    const Scene scene = sim_.build();
    std::filesystem::path ffmpeg;
    if (!video_.empty()) {
      ffmpeg = find_on_path("ffmpeg");
      if (ffmpeg.empty())
        throw Unsupported(cat("--video ", video_, " needs ffmpeg, which is not on PATH (Debian: apt install ffmpeg); "
                              "without --video the PNG frames are written as usual"));
      // ffmpeg picks the container from the name's extension and seeks in the file: a file it
      // must be. It writes a temporary name beside it (same extension), renamed when complete.
      if (resolve_output(video_).kind != OutputTarget::Kind::regular)
        throw InvalidInput(cat("--video ", video_, ": a video must be a file (ffmpeg seeks in it), not stdout or a device"));
    }
    std::error_code ec;
    std::filesystem::create_directories(dir_, ec);
    if (ec) throw InvalidInput(cat("cannot create the frame directory ", dir_, ": ", ec.message()));
    check_writable(std::filesystem::path(dir_) / (prefix_ + "step_000000.png"));

    ValidationCounter messages(sim_.validate, "sph render: ");
    auto backend = sim_.make_backend();
    if (!backend->can_draw())
      throw InvalidInput(cat("the ", sim_.backend, " backend cannot draw: render with --backend vulkan or opengl"));
    const DeviceInfo& dev = backend->device();
    std::printf("backend   %s: %s (%s%s)\n", dev.api.c_str(), dev.device.c_str(), dev.driver.c_str(),
                dev.software ? ", software: CPU numbers" : "");
    std::printf("scene     %s, preset %s, %dD, N = %lld, dt %.6g\n", scene.name.c_str(),
                std::string(to_string(scene.preset)).c_str(), scene.config->dimension,
                static_cast<long long>(scene.config->particles), scene.config->dt);

    // Densities and pressures as the first step's density pass computes them, so that the first
    // frame (and a density or pressure range by default) shows them rather than zeros. Harmless
    // to the simulation: the density pass overwrites them before anything reads them.
    const ParticleState initial = with_density_and_pressure(scene);
    backend->load(scene.config, initial);
    const ColorField field = draw_.field();
    const DrawSettings settings = draw_.settings(scene, initial, draw_.width(), draw_.height(), field);
    std::printf("frames    %u x %u, %s, points %.3g px%s, %s camera%s%s, every %lld steps to %s\n", settings.width,
                settings.height, DrawOptions::describe(settings).c_str(), static_cast<double>(settings.point_size),
                settings.round_points ? " (round)" : "", draw_.orbit_camera(scene) ? "orbit" : "ortho",
                settings.box_outline ? ", box outlined" : "", draw_.color_bar_drawn(settings) ? ", colour bar" : "",
                static_cast<long long>(every), dir_.c_str());

    const int digits = std::max(6, static_cast<int>(std::to_string(steps).size()));
    BlowUpDetector detector(scene.config, scene.started_outside);
    int written = 0;
    BatchTiming total{0, 0.0, 0.0, 0.0, TimingSource::cpu};
    bool stable = true;
    std::int64_t steps_done = 0;
    for (std::int64_t done = 0;;) {
      steps_done = done;
      backend->draw(settings);
      std::string number = std::to_string(done);
      number.insert(0, static_cast<std::size_t>(std::max(0, digits - static_cast<int>(number.size()))), '0');
      const std::filesystem::path file = std::filesystem::path(dir_) / (prefix_ + "step_" + number + ".png");
      Image image = backend->read_image();
      if (draw_.color_bar_drawn(settings)) draw_color_bar(image, settings);
      write_png(file, image);
      ++written;
      std::printf("frame     step %lld (t = %.6g s) -> %s\n", static_cast<long long>(done),
                  static_cast<double>(done) * scene.config->dt, file.c_str());
      std::fflush(stdout);
      if (stable && done > 0 && !detector.check(done, backend->read_state())) {
        stable = false;
        std::printf("unstable  at step %lld: %s%s\n", static_cast<long long>(done), detector.verdict().message.c_str(),
                    keep_going_ ? " (--keep-going: the frames go on)" : "");
        if (!keep_going_) break;
      }
      if (done >= steps) break;
      const int k = static_cast<int>(std::min(every, steps - done));
      accumulate(total, backend->step(k));
      done += k;
    }
    std::printf("done      %d frames; %lld steps in %.4g s (%s)%s\n", written, static_cast<long long>(steps_done),
                total.device_seconds, std::string(to_string(total.source)).c_str(),
                stable ? "" : ("; UNSTABLE: " + detector.verdict().message).c_str());
    backend.reset();  // torn down before the messages are counted: its messages count too
    messages.check();

    if (!video_.empty()) {
      const std::string pattern = (std::filesystem::path(dir_) / (prefix_ + "step_*.png")).string();
      const std::filesystem::path target = resolve_output(video_).target;
      const std::filesystem::path folder = target.parent_path().empty() ? std::filesystem::path(".") : target.parent_path();
      std::filesystem::create_directories(folder, ec);
      if (ec) throw Error(cat("cannot create the folder '", folder.string(), "' for ", video_, ": ", ec.message()));
      const std::filesystem::path temp = folder / cat(".sph-tmp-", ::getpid(), "-video", target.extension().string());
      const int rc = run_process({ffmpeg.string(), "-y", "-loglevel", "error", "-framerate", cat(fps_),
                                  "-pattern_type", "glob", "-i", pattern, "-vf",
                                  "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p",
                                  temp.string()});
      if (rc == 0) std::filesystem::rename(temp, target, ec);
      if (rc != 0 || ec) {
        std::error_code ignored;
        std::filesystem::remove(temp, ignored);  // an earlier video stays as it was
        if (rc != 0) throw Error(cat("ffmpeg exited with status ", rc, " encoding ", video_, " from ", pattern));
        throw Error(cat("cannot rename ", temp.string(), " to ", target.string(), ": ", ec.message()));
      }
      std::printf("video     %s (%d frames at %g fps)\n", video_.c_str(), written, fps_);
    }
    return stable ? 0 : 3;
  }

 private:
  SimulationOptions sim_;
  DrawOptions draw_;
  std::string dir_;
  std::string every_text_ = "100";
  std::string steps_text_ = "1000";
  std::string prefix_;
  std::string video_;
  double fps_ = 30.0;
  bool keep_going_ = false;
};

}  // namespace

std::unique_ptr<Subcommand> make_render_command() { return std::make_unique<RenderCommand>(); }

}  // namespace sph::cli
