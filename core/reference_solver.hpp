#pragma once
// The CPU reference: Algorithm 1 of the paper in double precision with the configuration's
// semantics, the expectation every GPU kernel is checked against. Also a Backend ("cpu").
#include <optional>
#include <vector>

#include "core/backend.hpp"
#include "core/cell_list.hpp"

namespace sph {

class ReferenceSolver {
 public:
  ReferenceSolver(const SimConfig& config, ParticleState initial);

  // The three passes of one step, exposed for tests.
  void density_pressure();                    // writes state().density, state().pressure
  const std::vector<glm::dvec3>& forces();    // force density F_i from current density/pressure
  void integrate();                           // uses the last forces(); applies the walls
  void step();                                // all three

  const ParticleState& state() const { return state_; }
  ParticleState& mutable_state() { return state_; }
  const SimConfig& config() const { return config_; }
  bool uses_grid() const { return grid_.has_value(); }

  // The paper's wall rule or every wall, per the configuration (public for tests).
  static void apply_walls(const SimParams& p, glm::dvec3& x, glm::dvec3& v);
  // The gate (SimParams::gate_x): x_old is the position before this step's move, t the time at
  // its end (public for tests).
  static void apply_gate(const SimParams& p, double t, const glm::dvec3& x_old, glm::dvec3& x, glm::dvec3& v);

 private:
  template <class F>
  void for_each_candidate(std::size_t i, F&& f) const;
  void rebuild_grid();

  SimConfig config_;
  KernelConstants k_;
  ParticleState state_;
  std::vector<glm::dvec3> force_;
  std::optional<CellList> grid_;
  std::int64_t steps_ = 0;
};

class CpuBackend : public Backend {
 public:
  CpuBackend();
  const DeviceInfo& device() const override { return info_; }
  using Backend::load;
  void load(const SimConfig& config, const ParticleState& initial, const Tuning& tuning) override;
  BatchTiming step(int k) override;
  // The three phases timed by the host clock (the grid's rebuild is part of density_pressure).
  PassProfile profile(int k) override;
  ParticleState read_state() override;
  NeighborMode active_neighbor_mode() const override;

 private:
  DeviceInfo info_;
  std::optional<ReferenceSolver> solver_;
};

}  // namespace sph
