#pragma once

// Writers for a run folder: CSV time series and trajectory (a header line, '.' decimals
// whatever the locale, numbers in the shortest form that reads back to the same double, fixed
// column order), a top-down image of the world for the plots, and summary helpers.
//
//   timeseries.csv      one row per second of sim time (TimeSeriesRow)
//   trajectory.csv      every trajectory sample, yaw in radians, t_s exact to the nanosecond
//   world_topdown.pgm   binary P5, 8 bit: wall 0, reachable free 255, other 128; row 0 = max y
//   world_topdown.json  origin_xy, resolution_m, width, height, z range (see WriteTopdown)

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "glocal/common/result.h"
#include "glocal/evaluation/reachable.h"
#include "glocal/evaluation/trajectory.h"

namespace glocal::evaluation {

struct TimeSeriesRow {
  double t_s = 0.0;
  double coverage_percent = 0.0;            // the paper's metric: observed / box volume
  double coverage_reachable_percent = 0.0;  // observed reachable / reachable voxels
  double observed_volume_m3 = 0.0;
  double distance_m = 0.0;
  double position_error_m = 0.0;
  double yaw_error_deg = 0.0;
  uint64_t collisions = 0;
  uint64_t scans = 0;

  bool operator==(const TimeSeriesRow&) const = default;
};

inline constexpr const char* kTimeSeriesHeader =
    "t_s,coverage_percent,coverage_reachable_percent,observed_volume_m3,distance_m,"
    "position_error_m,yaw_error_deg,collisions,scans";
inline constexpr const char* kTrajectoryHeader =
    "t_s,x_true,y_true,z_true,yaw_true,x_est,y_est,z_est,yaw_est";

// Appends rows to a CSV file it created (an existing file is replaced). Every row is flushed,
// so a run that dies keeps what it recorded.
class TimeSeriesWriter {
 public:
  static Result<TimeSeriesWriter> Open(const std::filesystem::path& path);
  Status Append(const TimeSeriesRow& row);
  const std::filesystem::path& path() const { return path_; }

 private:
  TimeSeriesWriter(std::filesystem::path path, std::ofstream out)
      : path_(std::move(path)), out_(std::move(out)) {}
  std::filesystem::path path_;
  std::ofstream out_;
};

// Reads a timeseries.csv back (strict: the exact header, nine numbers per row).
Result<std::vector<TimeSeriesRow>> ReadTimeSeries(const std::filesystem::path& path);

class TrajectoryWriter {
 public:
  static Result<TrajectoryWriter> Open(const std::filesystem::path& path);
  Status Append(const TrajectorySample& sample);
  const std::filesystem::path& path() const { return path_; }

 private:
  TrajectoryWriter(std::filesystem::path path, std::ofstream out)
      : path_(std::move(path)), out_(std::move(out)) {}
  std::filesystem::path path_;
  std::ofstream out_;
};

// Every sample of `samples` in one go.
Status WriteTrajectoryCsv(const std::filesystem::path& path,
                          std::span<const TrajectorySample> samples);

// Reads a trajectory.csv back (strict: the exact header, nine numbers per row); distance_m is
// not stored and is summed again along the true positions.
Result<std::vector<TrajectorySample>> ReadTrajectory(const std::filesystem::path& path);

inline constexpr uint8_t kTopdownWall = 0;
inline constexpr uint8_t kTopdownFree = 255;
inline constexpr uint8_t kTopdownOther = 128;

// A top-down slice of the reachable-space grid, one pixel per voxel column.
struct TopdownImage {
  int width = 0;                // dims.x
  int height = 0;               // dims.y
  std::vector<uint8_t> pixels;  // row-major, row 0 is the row of largest y (image convention)
  double origin_x_m = 0.0;      // world x, y of the image's lower-left corner (grid min corner)
  double origin_y_m = 0.0;
  double resolution_m = 0.0;
  int layer_first = 0;  // the z layers used, inclusive
  int layer_last = 0;
  double z_min_m = 0.0;  // their extent: bottom face of layer_first, top face of layer_last
  double z_max_m = 0.0;

  uint8_t At(int x, int y) const {  // x, y grid indices (y up)
    return pixels[static_cast<size_t>(height - 1 - y) * static_cast<size_t>(width) +
                  static_cast<size_t>(x)];
  }
};

// The layers whose centre lies within z_m +- half_height_m (at least the layer holding z_m,
// clamped into the grid): a column with an occupied voxel in any of them is a wall, else one
// with a reachable voxel is free, else other.
TopdownImage MakeTopdown(const ReachableSpace& space, double z_m, double half_height_m = 0.5);

// world_topdown.pgm and world_topdown.json. The JSON holds origin_xy [x, y] (the lower-left
// corner in world metres), resolution_m, width, height, z_range_m [min, max], layers
// [first, last], and the pixel values of wall, free and other.
Status WriteTopdown(const TopdownImage& image, const std::filesystem::path& pgm_path,
                    const std::filesystem::path& json_path);

// The first sim time at which coverage (coverage_reachable_percent if reachable_metric, else
// coverage_percent) reached `percent`, interpolated linearly between the rows around it; the
// first row's time if it already starts there; nullopt if it never gets there.
std::optional<double> TimeToReach(std::span<const TimeSeriesRow> rows, double percent,
                                  bool reachable_metric);

}  // namespace glocal::evaluation
