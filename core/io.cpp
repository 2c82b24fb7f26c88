#include "core/io.hpp"

#include <cerrno>
#include <fcntl.h>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <csignal>
#include <system_error>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "core/build_info.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph {

namespace fs = std::filesystem;

namespace {
fs::path directory_of(const fs::path& path) {
  const fs::path dir = path.parent_path();
  return dir.empty() ? fs::path(".") : dir;
}

// fsync of a file or a directory (the rename's entry); a file system that cannot sync a
// directory (EINVAL) is not an error.
void sync_to_disk(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(cat("cannot open '", path.string(), "' to sync it: ", std::strerror(errno)));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL) throw Error(cat("syncing '", path.string(), "' failed: ", std::strerror(err)));
}
}  // namespace

void check_writable(const fs::path& path) {
  const fs::path dir = directory_of(path);
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InvalidInput(cat("cannot write '", path.string(), "': directory '", dir.string(), "' does not exist"));
  if (::access(dir.c_str(), W_OK) != 0)
    throw InvalidInput(cat("cannot write '", path.string(), "': directory '", dir.string(), "' is not writable"));
  if (fs::is_directory(path, ec))
    throw InvalidInput(cat("cannot write '", path.string(), "': it is a directory"));
}

void remove_stale_temporaries(const fs::path& path) {
  const std::string prefix = cat(".", path.filename().string(), ".tmp-");
  std::error_code ec;
  for (fs::directory_iterator it(directory_of(path), ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = name.substr(prefix.size());  // "PID-RANDOM"
    const auto dash = rest.find('-');
    if (dash == 0 || dash == std::string::npos || rest.find_first_not_of("0123456789") != dash) continue;
    const long pid = std::strtol(rest.substr(0, dash).c_str(), nullptr, 10);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
    std::error_code ignored;
    fs::remove(it->path(), ignored);
  }
}

void write_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  check_writable(path);
  std::random_device rd;
  const fs::path tmp = directory_of(path) / cat(".", path.filename().string(), ".tmp-", ::getpid(), "-", rd());
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw Error(cat("cannot create '", tmp.string(), "': ", std::strerror(errno)));
      write(out);
      out.flush();
      if (!out) throw Error(cat("writing '", path.string(), "' failed"));
    }
    // On disk before the rename makes it visible: after a power cut the target is the old file
    // or the new one, never an empty one.
    sync_to_disk(tmp);
    fs::rename(tmp, path);
    sync_to_disk(directory_of(path));
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

void write_json_atomically(const fs::path& path, const nlohmann::json& j) {
  write_atomically(path, [&](std::ostream& out) { out << j.dump(2) << '\n'; });
}

void write_csv(const fs::path& path, const ParticleState& s) {
  const bool d3 = s.dimension == 3;
  write_atomically(path, [&](std::ostream& out) {
    out.precision(9);
    out << (d3 ? "x,y,z,vx,vy,vz,density,pressure\n" : "x,y,vx,vy,density,pressure\n");
    for (std::size_t i = 0; i < s.size(); ++i) {
      const auto& x = s.position[i];
      const auto& v = s.velocity[i];
      out << x.x << ',' << x.y << ',';
      if (d3) out << x.z << ',';
      out << v.x << ',' << v.y << ',';
      if (d3) out << v.z << ',';
      out << s.density[i] << ',' << s.pressure[i] << '\n';
    }
  });
}

void write_vtk(const fs::path& path, const ParticleState& s) {
  write_atomically(path, [&](std::ostream& out) {
    out.precision(9);
    out << "# vtk DataFile Version 3.0\nsph-bench particles\nASCII\nDATASET POLYDATA\n";
    out << "POINTS " << s.size() << " double\n";
    for (const auto& x : s.position) out << x.x << ' ' << x.y << ' ' << x.z << '\n';
    out << "VERTICES " << s.size() << ' ' << 2 * s.size() << '\n';
    for (std::size_t i = 0; i < s.size(); ++i) out << "1 " << i << '\n';
    out << "POINT_DATA " << s.size() << "\nVECTORS velocity double\n";
    for (const auto& v : s.velocity) out << v.x << ' ' << v.y << ' ' << v.z << '\n';
    out << "SCALARS density double 1\nLOOKUP_TABLE default\n";
    for (double d : s.density) out << d << '\n';
    out << "SCALARS pressure double 1\nLOOKUP_TABLE default\n";
    for (double p : s.pressure) out << p << '\n';
  });
}

nlohmann::json to_json(const SimParams& p) {
  auto vec = [&](const glm::dvec3& v) {
    nlohmann::json a = nlohmann::json::array();
    for (int i = 0; i < p.dimension; ++i) a.push_back(v[i]);
    return a;
  };
  return {{"dimension", p.dimension},
          {"particles", p.particles},
          {"h", p.h},
          {"mass", p.mass},
          {"rest_density", p.rest_density},
          {"stiffness", p.stiffness},
          {"viscosity", p.viscosity},
          {"gravity", vec(p.gravity)},
          {"dt", p.dt},
          {"box", {{"min", vec(p.box.min)}, {"max", vec(p.box.max)}}},
          {"wall_model", to_string(p.wall_model)},
          {"wall_damping", p.wall_damping},
          {"clamp_pressure", p.clamp_pressure},
          {"kernels", to_string(p.kernels)},
          {"pressure_form", to_string(p.pressure_form)},
          {"pressure_kernel", to_string(p.pressure_kernel)},
          {"neighbor", to_string(p.neighbor_mode)},
          {"workgroup_size", p.workgroup_size},
          {"deterministic", p.deterministic},
          {"gate", p.has_gate() ? nlohmann::json{{"x", p.gate_x}, {"speed", p.gate_speed}} : nlohmann::json(nullptr)}};
}

nlohmann::json to_json(const Metrics& m) {
  return {{"particles", m.particles},
          {"density_dev_mean_pct", m.density_dev_mean_pct},
          {"density_dev_max_pct", m.density_dev_max_pct},
          {"density_min", m.density_min},
          {"density_max", m.density_max},
          {"kinetic_energy", m.kinetic_energy},
          {"potential_energy", m.potential_energy},
          {"internal_energy", m.internal_energy},
          {"total_energy", m.total_energy},
          {"momentum", {m.momentum.x, m.momentum.y, m.momentum.z}},
          {"surge_front", m.surge_front},
          {"non_finite", m.non_finite},
          {"outside_box", m.outside_box},
          {"max_speed", m.max_speed},
          {"max_step_move_h", m.max_step_move_h}};
}

nlohmann::json to_json(const DeviceInfo& d) {
  return {{"api", d.api},
          {"api_version", d.api_version},
          {"device", d.device},
          {"driver", d.driver},
          {"software", d.software},
          {"limits",
           {{"max_workgroup_size_x", d.limits.max_workgroup_size_x},
            {"max_workgroup_invocations", d.limits.max_workgroup_invocations},
            {"max_workgroup_count", {d.limits.max_workgroup_count[0], d.limits.max_workgroup_count[1],
                                     d.limits.max_workgroup_count[2]}},
            {"max_storage_buffer_bytes", d.limits.max_storage_buffer_bytes},
            {"device_memory_bytes", d.limits.device_memory_bytes},
            {"max_shared_memory_bytes", d.limits.max_shared_memory_bytes}}}};
}

nlohmann::json to_json(const StabilityVerdict& v) {
  return {{"stable", v.stable},           {"reason", to_string(v.reason)}, {"step", v.step},
          {"message", v.message},         {"warning", v.warning},
          {"max_step_move_h", v.max_step_move_h},
          {"started_outside", v.started_outside},
          {"started_outside_non_finite", v.started_outside_non_finite}};
}

std::string git_commit() { return kGitCommit; }
std::string build_type() { return kBuildType; }

}  // namespace sph
