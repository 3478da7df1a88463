#include "glocal/sensing/place_recognition.h"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>
#include <utility>

namespace glocal::sensing {

void RecognizableArea::Validate(ConfigErrors& e) const {
  e.Check(center.size() == 3, "center", center, "must have 3 elements [x, y, z]");
  e.Check(radius_m > 0.0, "radius_m", radius_m, "must be > 0");
  e.Check(detection_probability_per_s >= 0.0 && detection_probability_per_s <= 1.0,
          "detection_probability_per_s", detection_probability_per_s, "must be in [0, 1]");
}

void PlaceRecognitionConfig::Validate(ConfigErrors& e) const {
  e.Check(update_period_s >= 1e-3, "update_period_s", update_period_s, "must be >= 0.001");
  e.Check(min_revisit_interval_s >= 0.0, "min_revisit_interval_s", min_revisit_interval_s,
          "must be >= 0");
  e.Check(sigma_xy_m >= 0.0, "sigma_xy_m", sigma_xy_m, "must be >= 0");
  e.Check(sigma_z_m >= 0.0, "sigma_z_m", sigma_z_m, "must be >= 0");
  e.Check(sigma_yaw_rad >= 0.0, "sigma_yaw_rad", sigma_yaw_rad, "must be >= 0");
  e.Check(delay_s >= 0.0, "delay_s", delay_s, "must be >= 0");
  e.Check(information_diag.size() == 4, "information_diag", information_diag,
          "must have 4 elements [x, y, z, yaw]");
  for (size_t i = 0; i < information_diag.size(); ++i) {
    e.Check(information_diag[i] > 0.0, "information_diag[" + std::to_string(i) + "]",
            information_diag[i], "must be > 0");
  }
}

PlaceRecognition::PlaceRecognition(const PlaceRecognitionConfig& config, uint64_t seed)
    : config_(config),
      rng_(seed, "sensing/place_recognition"),
      areas_(config.areas.size()),
      update_period_(SimTime::FromSeconds(config.update_period_s)),
      delay_(SimTime::FromSeconds(config.delay_s)),
      min_revisit_interval_(SimTime::FromSeconds(config.min_revisit_interval_s)) {
  const ConfigErrors errors = ValidateConfig(config_, "place_recognition");
  if (!errors.ok()) {
    std::cerr << "glocal: invalid PlaceRecognitionConfig:\n" << errors.ToString();
    std::abort();
  }
}

void PlaceRecognition::Update(SimTime now, const Pose4Dof& true_pose_W) {
  if (areas_.empty()) return;
  const bool update_due = now >= update_period_ * next_update_index_;
  if (update_due) {
    // The next due time is the first multiple of the period after now, whatever the tick.
    next_update_index_ = now.nanoseconds() / update_period_.nanoseconds() + 1;
  }
  for (uint32_t a = 0; a < areas_.size(); ++a) {
    const RecognizableArea& spec = config_.areas[a];
    AreaState& area = areas_[a];
    const Vector3 center(spec.center[0], spec.center[1], spec.center[2]);
    const bool inside = (true_pose_W.position() - center).norm() < spec.radius_m;
    if (inside && !area.inside) {
      Visit visit;
      visit.entry = now;
      visit.entry_pose_W = true_pose_W;
      visit.closed_with_earlier.assign(area.visits.size(), false);
      area.visits.push_back(std::move(visit));
    } else if (!inside && area.inside) {
      area.visits.back().end = now;
    }
    area.inside = inside;
    if (inside && update_due) Detect(now, true_pose_W, a, area);
  }
}

void PlaceRecognition::Detect(SimTime now, const Pose4Dof& true_pose_W, uint32_t area_index,
                              AreaState& area) {
  const double p = config_.areas[area_index].detection_probability_per_s;
  const double p_update = 1.0 - std::pow(1.0 - p, config_.update_period_s);
  Visit& current = area.visits.back();
  for (size_t i = 0; i + 1 < area.visits.size(); ++i) {
    const Visit& earlier = area.visits[i];
    if (current.closed_with_earlier[i]) continue;
    if (earlier.end + min_revisit_interval_ > now) continue;
    if (!rng_.Bernoulli(p_update)) continue;
    current.closed_with_earlier[i] = true;
    const Pose4Dof truth = earlier.entry_pose_W.Inverse() * true_pose_W;
    const double dx = rng_.Normal(0.0, config_.sigma_xy_m);
    const double dy = rng_.Normal(0.0, config_.sigma_xy_m);
    const double dz = rng_.Normal(0.0, config_.sigma_z_m);
    const double dyaw = rng_.Normal(0.0, config_.sigma_yaw_rad);
    LoopClosureEvent event;
    event.stamp_from = earlier.entry;
    event.stamp_to = now;
    event.T_from_to = Pose4Dof(truth.position() + Vector3(dx, dy, dz), truth.yaw() + dyaw);
    event.detected = now;
    event.area = area_index;
    queue_.push_back(event);
  }
}

std::vector<LoopClosureEvent> PlaceRecognition::TakeDue(SimTime now) {
  std::vector<LoopClosureEvent> due;
  // Detection order is delivery order: the delay is the same for every closure.
  while (!queue_.empty() && queue_.front().detected + delay_ <= now) {
    due.push_back(queue_.front());
    queue_.pop_front();
  }
  return due;
}

}  // namespace glocal::sensing
