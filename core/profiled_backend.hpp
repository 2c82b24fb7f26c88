#pragma once
// A Backend whose every batch runs through the wrapped backend's profile(): each step is timed
// pass by pass (a device timestamp before and after every pass), and the sum since the last load
// is kept. Any code that steps a Backend (sph run, the validation studies) gets the breakdown by
// being handed this wrapper instead; its batch timing is the profiled one (slightly perturbed).
#include <memory>

#include "core/backend.hpp"

namespace sph {

class ProfiledBackend final : public Backend {
 public:
  explicit ProfiledBackend(std::unique_ptr<Backend> inner);

  const DeviceInfo& device() const override { return inner_->device(); }
  using Backend::load;
  void load(const SimConfig& config, const ParticleState& initial, const Tuning& tuning) override;
  BatchTiming step(int k) override;
  PassProfile profile(int k) override { return inner_->profile(k); }
  ParticleState read_state() override { return inner_->read_state(); }
  NeighborMode active_neighbor_mode() const override { return inner_->active_neighbor_mode(); }
  std::vector<ModuleDigest> module_digests() const override { return inner_->module_digests(); }
  std::vector<PassPipelineStatistics> pipeline_statistics() const override { return inner_->pipeline_statistics(); }
  StageGroups grid_stage_groups() const override { return inner_->grid_stage_groups(); }
  std::uint64_t buffer_bytes() const override { return inner_->buffer_bytes(); }
  bool can_draw() const override { return inner_->can_draw(); }
  BatchTiming frames(int k, const DrawSettings& draw) override { return inner_->frames(k, draw); }
  void draw(const DrawSettings& draw) override { inner_->draw(draw); }
  Image read_image() override { return inner_->read_image(); }

  // The passes of every batch since the last load (or take_profile()).
  const PassProfile& passes() const { return profile_; }
  PassProfile take_profile();

 private:
  std::unique_ptr<Backend> inner_;
  PassProfile profile_;
};

}  // namespace sph
