#pragma once
// Output files are written atomically: to a temporary file beside the target, then renamed, so a
// crash or an error never leaves a half-written result.
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "core/backend.hpp"
#include "core/metrics.hpp"
#include "core/particle_state.hpp"
#include "core/sim_config.hpp"

namespace sph {

// Throws InvalidInput when the directory does not exist or is not writable (checked before any
// work is done, see check_writable), Error when writing fails.
void write_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);
void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& j);
// Fails early, before a long run, when `path` cannot be created.
void check_writable(const std::filesystem::path& path);
// Removes the temporary files of atomic writes to `path` (".NAME.tmp-PID-...") left by a process
// that no longer runs (killed with SIGKILL, a power cut); those of live processes stay.
void remove_stale_temporaries(const std::filesystem::path& path);

// CSV with header x,y[,z],vx,vy[,vz],density,pressure.
void write_csv(const std::filesystem::path& path, const ParticleState& state);
// Legacy VTK polydata (ParaView): points with velocity, density and pressure.
void write_vtk(const std::filesystem::path& path, const ParticleState& state);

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

}  // namespace sph
