#pragma once

// Simulated place recognition: loop closures between visits of configured areas (the original's
// place_recognition_simulator, used in the paper's tunnels), drawn from ground truth.
//
// A visit is one continuous stay inside an area, tracked at every Update (every tick); it is
// represented by its entry time and true pose. Every update_period_s while the robot is inside
// an area, each earlier visit of that area that ended at least min_revisit_interval_s ago and
// has not been closed against the current visit yet is detected with probability
// 1 - (1 - detection_probability_per_s)^update_period_s, so the rate per second does not depend
// on the update or tick period. A detection emits one closure (from = the earlier visit's entry,
// to = now) and closes that pair of visits for good. Closures are delivered delay_s after their
// detection, in detection order.

#include <cstdint>
#include <deque>
#include <vector>

#include "glocal/common/config.h"
#include "glocal/common/random.h"
#include "glocal/common/time.h"
#include "glocal/common/transform.h"

namespace glocal::sensing {

struct RecognizableArea {
  std::vector<double> center = {0.0, 0.0, 0.0};
  double radius_m = 5.0;
  double detection_probability_per_s = 0.1;

  template <class V>
  void VisitFields(V& v) {
    v("center", center, "[x, y, z] of the area's centre in m (world frame)");
    v("radius_m", radius_m, "the robot is inside when closer than this to the centre");
    v("detection_probability_per_s", detection_probability_per_s,
      "probability per second of recognising one earlier visit, [0, 1]");
  }
  void Validate(ConfigErrors& e) const;
};

struct PlaceRecognitionConfig {
  std::vector<RecognizableArea> areas;  // empty: place recognition off
  double update_period_s = 1.0;
  double min_revisit_interval_s = 10.0;
  double sigma_xy_m = 0.15;
  double sigma_z_m = 0.05;
  double sigma_yaw_rad = 0.05;
  double delay_s = 12.0;
  std::vector<double> information_diag = {100.0, 100.0, 200.0, 200.0};

  template <class V>
  void VisitFields(V& v) {
    v("areas", areas, "areas where earlier visits are recognised (empty: off)");
    v("update_period_s", update_period_s, "detections are drawn this often");
    v("min_revisit_interval_s", min_revisit_interval_s,
      "an earlier visit must have ended at least this long ago to be recognised");
    v("sigma_xy_m", sigma_xy_m, "std of the closure's x and y noise");
    v("sigma_z_m", sigma_z_m, "std of the closure's z noise");
    v("sigma_yaw_rad", sigma_yaw_rad, "std of the closure's yaw noise");
    v("delay_s", delay_s, "a closure is delivered this long after its detection");
    v("information_diag", information_diag,
      "[x, y, z, yaw] diagonal of the closure's information matrix");
  }
  void Validate(ConfigErrors& e) const;
};

struct LoopClosureEvent {
  SimTime stamp_from;
  SimTime stamp_to;
  Pose4Dof T_from_to;  // T_W_from^-1 * T_W_to (true), plus noise on x, y, z and yaw
  SimTime detected;
  uint32_t area = 0;  // index into PlaceRecognitionConfig::areas
};

class PlaceRecognition {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts with its errors. Draws
  // come from Rng(seed, "sensing/place_recognition").
  PlaceRecognition(const PlaceRecognitionConfig& config, uint64_t seed);

  // Called every tick with non-decreasing times. Tracks visits on every call; draws detections
  // at the first call at or after each multiple of update_period_s.
  void Update(SimTime now, const Pose4Dof& true_pose_W);
  // The closures whose delivery time (detected + delay_s) is <= now, in detection order; each
  // is returned once.
  std::vector<LoopClosureEvent> TakeDue(SimTime now);

  size_t pending() const { return queue_.size(); }
  const PlaceRecognitionConfig& config() const { return config_; }

 private:
  struct Visit {
    SimTime entry;
    Pose4Dof entry_pose_W;
    SimTime end = SimTime::Max();           // first time seen outside; Max while ongoing
    std::vector<bool> closed_with_earlier;  // [i]: closed against earlier visit i
  };
  struct AreaState {
    std::vector<Visit> visits;  // chronological; the last may be ongoing
    bool inside = false;
  };

  void Detect(SimTime now, const Pose4Dof& true_pose_W, uint32_t area_index, AreaState& area);

  PlaceRecognitionConfig config_;
  Rng rng_;
  std::vector<AreaState> areas_;
  SimTime update_period_;
  SimTime delay_;
  SimTime min_revisit_interval_;
  int64_t next_update_index_ = 0;  // the next update is due at next_update_index_ * period
  std::deque<LoopClosureEvent> queue_;
};

}  // namespace glocal::sensing
