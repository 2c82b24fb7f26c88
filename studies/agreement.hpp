#pragma once
// Study 1: each backend against the CPU double-precision reference, per scene and preset, after
// 1, 10, 100 and 1000 steps: position deviation (max, RMS and median, in h), density deviation
// (max |rho_a - rho_b| / rho0) and the relative difference of kinetic and total energy.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "studies/run.hpp"

namespace sph::studies {

struct AgreementCase {
  std::string scene;
  Preset preset = Preset::physical;
};
// Every built-in scene with every preset it supports (the paper preset is 2D).
std::vector<AgreementCase> default_agreement_cases();

struct AgreementSettings {
  std::vector<std::string> backends = {"vulkan", "opengl"};
  std::vector<AgreementCase> cases = default_agreement_cases();
  std::int64_t particles = 2000;
  std::vector<std::int64_t> checkpoints = {1, 10, 100, 1000};
  // Neighbour modes the backends run (names as for --neighbour); empty string: the preset's.
  std::vector<std::string> neighbours = {""};
  Overrides extra;
};

struct AgreementPoint {
  std::string backend, scene, neighbour;  // the mode that ran
  Preset preset = Preset::physical;
  std::int64_t particles = 0, step = 0;
  StateDeviation deviation;
  double median_position_h = 0.0;
  double kinetic_energy_rel = 0.0;  // |KE_b - KE_ref| / KE_ref
  double total_energy_rel = 0.0;    // |E_b - E_ref| / |E_ref|
  bool stable = true;               // the backend's run passed the detector up to this step
};

struct AgreementStudy {
  AgreementSettings settings;
  std::vector<AgreementPoint> points;
  std::vector<std::string> skipped;  // "backend: reason" for backends with no device here
};
AgreementStudy run_agreement_study(const AgreementSettings& settings, BackendPool& pool, Progress& progress);
nlohmann::json to_json(const AgreementStudy& study);

// Deviation statistics of two states of the same particles (compare_states plus the median and
// the energies).
AgreementPoint compare_to_reference(const SimConfig& config, const ParticleState& reference, const ParticleState& state);

}  // namespace sph::studies
