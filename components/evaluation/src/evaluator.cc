#include "glocal/evaluation/evaluator.h"

#include <cmath>
#include <numbers>

namespace glocal::evaluation {

namespace {
constexpr double kDegPerRad = 180.0 / std::numbers::pi;
}  // namespace

Result<std::unique_ptr<Evaluator>> Evaluator::Create(const EvaluationConfig& config,
                                                     const std::filesystem::path& run_dir) {
  auto world = world::BuildWorld(config.world);
  if (!world.ok()) return Error{"world: " + world.reason()};
  auto reachable = ReachableSpace::Build(world->mesh, world->bounds, config.coverage.voxel_size_m,
                                         world->start.position());
  if (!reachable.ok()) return Error{"reachable space: " + reachable.reason()};
  std::unique_ptr<Evaluator> e(
      new Evaluator(config, run_dir, std::move(world).value(), std::move(reachable).value()));
  if (!run_dir.empty()) {
    auto writer = TimeSeriesWriter::Open(run_dir / "timeseries.csv");
    if (!writer.ok()) return Error{writer.reason()};
    e->timeseries_.emplace(std::move(writer).value());
  }
  return e;
}

Evaluator::Evaluator(const EvaluationConfig& config, std::filesystem::path run_dir,
                     world::World world, ReachableSpace reachable)
    : config_(config),
      run_dir_(std::move(run_dir)),
      world_(std::move(world)),
      coverage_(config.coverage, world_.bounds),
      reachable_(std::move(reachable)),
      period_(SimTime::FromSeconds(config.timeseries_period_s)) {}

bool Evaluator::AddPose(SimTime t, const Pose4Dof& true_W, const Pose4Dof& estimate_O,
                        uint32_t collisions) {
  if (!trajectory_.Add(t, true_W, estimate_O)) return false;
  collisions_ = collisions;
  return true;
}

void Evaluator::AddScan(const Transform& T_W_S, std::span<const float> x_S,
                        std::span<const float> y_S, std::span<const float> z_S) {
  coverage_.IntegrateScan(T_W_S, x_S, y_S, z_S);
}

void Evaluator::NoteFinished(const std::string& reason) {
  finished_ = true;
  finished_reason_ = reason;
}

TimeSeriesRow Evaluator::RowAt(SimTime t) const {
  TimeSeriesRow row;
  row.t_s = static_cast<double>(t.nanoseconds()) / 1e9;  // 12.7, not 12.700000000000001
  row.coverage_percent = 100.0 * coverage_.coverage();
  row.coverage_reachable_percent = 100.0 * ReachableCoverage(coverage_, reachable_);
  row.observed_volume_m3 = coverage_.observed_volume_m3();
  row.distance_m = trajectory_.distance_m();
  row.position_error_m = trajectory_.empty() ? 0.0 : trajectory_.position_error_m();
  row.yaw_error_deg = trajectory_.empty() ? 0.0 : trajectory_.yaw_error_rad() * kDegPerRad;
  row.collisions = collisions_;
  row.scans = coverage_.scans();
  return row;
}

Status Evaluator::Append(const TimeSeriesRow& row) {
  rows_.push_back(row);
  if (timeseries_) return timeseries_->Append(row);
  return Status::Ok();
}

Status Evaluator::Tick(SimTime now) {
  while (next_row_ <= now) {
    if (Status s = Append(RowAt(next_row_)); !s.ok()) return s;
    next_row_ = next_row_ + period_;
  }
  return Status::Ok();
}

Metrics Evaluator::Current() const {
  Metrics m;
  const TimeSeriesRow now = RowAt(SimTime::Zero());
  m.coverage_percent = now.coverage_percent;
  m.coverage_reachable_percent = now.coverage_reachable_percent;
  m.observed_volume_m3 = now.observed_volume_m3;
  m.reachable_volume_m3 = reachable_.reachable_volume_m3();
  m.t50_s = TimeToReach(rows_, 50.0, true);
  m.t90_s = TimeToReach(rows_, 90.0, true);
  m.finished = finished_;
  m.finished_reason = finished_reason_;
  m.collisions = collisions_;
  m.collided = collisions_ > 0;
  m.distance_m = trajectory_.distance_m();
  m.drift_position_m_per_100m = trajectory_.position_error_at_m(config_.drift_distance_m);
  if (auto yaw = trajectory_.yaw_error_at_m(config_.drift_distance_m)) {
    m.drift_yaw_deg_per_100m = *yaw * kDegPerRad;
  }
  if (!trajectory_.empty()) {
    m.position_error_final_m = trajectory_.position_error_m();
    m.yaw_error_final_deg = trajectory_.yaw_error_rad() * kDegPerRad;
  }
  m.position_error_max_m = trajectory_.max_position_error_m();
  m.trajectory_hash = trajectory_.hash();
  m.scans = coverage_.scans();
  return m;
}

Result<Metrics> Evaluator::Finish(SimTime end) {
  if (rows_.empty() || rows_.back().t_s < end.seconds()) {
    if (Status s = Append(RowAt(end)); !s.ok()) return Error{s.reason()};
  }
  if (!run_dir_.empty()) {
    if (Status s = WriteTrajectoryCsv(run_dir_ / "trajectory.csv", trajectory_.samples());
        !s.ok()) {
      return Error{s.reason()};
    }
    const TopdownImage image = MakeTopdown(reachable_, world_.start.position().z());
    if (Status s =
            WriteTopdown(image, run_dir_ / "world_topdown.pgm", run_dir_ / "world_topdown.json");
        !s.ok()) {
      return Error{s.reason()};
    }
  }
  return Current();
}

}  // namespace glocal::evaluation
