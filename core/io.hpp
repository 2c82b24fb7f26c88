#pragma once
// Output files, one rule for every command (sph run, render, validate, devices; sph-bench's results):
// - "-" is stdout;
// - a path is followed through its symlinks to what it names;
// - a character device (/dev/null, a terminal) or a FIFO is written straight through;
// - anything else is a regular file or a new name, replaced atomically: written to a temporary
//   file with a short name (".sph-tmp-PID-RANDOM") in the same folder, checked, fsync'd, renamed
//   onto the target, the folder fsync'd; on any failure the temporary file goes, an earlier file
//   stays as it was, and the error is an sph::Error (exit code 1);
// - missing parent folders are created;
// - check_writable checks all of that before any work is done (InvalidInput, exit code 2).
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "core/backend.hpp"
#include "core/metrics.hpp"
#include "core/particle_state.hpp"
#include "core/sim_config.hpp"

namespace sph {

// Where an output path leads.
struct OutputTarget {
  enum class Kind {
    standard_output,  // "-" (or /dev/stdout): the process's stdout
    stream,           // a character device, a FIFO or another open descriptor: written straight through
    regular,          // a regular file or a name not yet taken: replaced atomically
  };
  Kind kind = Kind::regular;
  std::filesystem::path given;   // as the user wrote it
  std::filesystem::path target;  // after symlinks: what is opened or replaced
};
// Follows `path` and checks what it can be checked without writing: the nearest existing folder
// is writable, the name fits the file system (NAME_MAX), it is not a directory or another kind of
// special file. Throws InvalidInput.
OutputTarget resolve_output(const std::filesystem::path& path);
// resolve_output, for a check before a long run.
void check_writable(const std::filesystem::path& path);

// One output being written. Regular targets go to the temporary file until commit(); the
// destructor removes it unless committed (an exception, an early return).
class OutputFile {
 public:
  explicit OutputFile(const std::filesystem::path& path);  // throws InvalidInput, Error
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  std::ostream& stream();
  const OutputTarget& target() const { return target_; }
  // The temporary file (regular targets), else empty.
  const std::filesystem::path& temp_path() const { return temp_; }
  // Regular targets: empties the temporary file to write it anew (nothing reached the target).
  void restart();
  // Checks that every byte was written, then (regular targets) syncs and renames. Throws Error
  // naming the path and the system's reason; the temporary file is removed then.
  void commit();

 private:
  struct Stream;
  void discard();
  OutputTarget target_;
  std::filesystem::path temp_;
  std::unique_ptr<Stream> out_;
  bool committed_ = false;
};

// Writes an output by the rule above. Throws InvalidInput for a path that cannot be written
// (see resolve_output), Error when writing fails.
void write_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);
void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& j);
// Removes temporary files of atomic writes in the folder of `path` left by processes that no
// longer run (killed with SIGKILL, a power cut); those of live processes stay.
void remove_stale_temporaries(const std::filesystem::path& path);
// Whether two outputs of one command both go to stdout (refused: they would mix).
bool is_standard_output(const std::filesystem::path& path);

// Flushes stdout and checks that everything printed there was written (`sph scenes > /dev/full`).
// Throws Error.
void finish_standard_output();

// CSV with header x,y[,z],vx,vy[,vz],density,pressure.
void write_csv(const std::filesystem::path& path, const ParticleState& state);
// Legacy VTK polydata (ParaView): points with velocity, density and pressure.
void write_vtk(const std::filesystem::path& path, const ParticleState& state);
// The same particles as VTK XML PolyData (.vtp, ASCII): the format a ParaView collection
// (.pvd) can list, which legacy .vtk is not.
void write_vtp(const std::filesystem::path& path, const ParticleState& state);
// A ParaView collection (.pvd): one DataSet per (time, file), the files named relative to it, so
// that ParaView opens the series as one animation.
void write_pvd(const std::filesystem::path& path, const std::vector<std::pair<double, std::string>>& entries);

// A time series of states in one folder (created by the first write if missing, as every output's
// folder is): particles_<step, 9 digits>.csv and .vtp per write, and particles.pvd listing the .vtp files by simulated time, rewritten after
// each (a stopped run leaves a valid index). Every file is written atomically.
class SeriesWriter {
 public:
  SeriesWriter(std::filesystem::path dir, double dt);
  void write(std::int64_t step, const ParticleState& state);
  const std::filesystem::path& dir() const { return dir_; }
  std::size_t written() const { return entries_.size(); }

 private:
  std::filesystem::path dir_;
  double dt_;
  std::vector<std::pair<double, std::string>> entries_;
};

nlohmann::json to_json(const SimParams& p);
nlohmann::json to_json(const Metrics& m);
nlohmann::json to_json(const DeviceInfo& d);
nlohmann::json to_json(const StabilityVerdict& v);
// steps, device_seconds, source, then either "unavailable" or the passes (ms per step, share of
// the span, executions), gap_ms_per_step and ms_per_step.
nlohmann::json to_json(const PassProfile& p);

// Build provenance for results.
std::string git_commit();
std::string build_type();
// "PROGRAM VERSION (commit COMMIT, BUILD build)": what --version prints.
std::string version_line(std::string_view program);

}  // namespace sph
