#pragma once

// Projective TSDF integration of lidar scans (voxblox's ProjectiveTsdfIntegrator as GLocal
// configures it, reference §2.1), with an exact inverse.
//
// A scan becomes a range image (rows = beams over the vertical field of view, columns = azimuths
// over 360 degrees; the minimum range wins per pixel). Every block crossed by a ray from the
// sensor to its return + truncation is touched; each voxel of a touched block is projected into
// the image and its range interpolated (bilinear, or the nearest-range neighbour when that is
// closer by more than half a truncation and more than discontinuity_range_fraction of its range:
// voxblox's rule alone mistakes a floor seen obliquely, whose rows lie 0.3 m apart at 5 m, for
// a depth edge, and paints free voxels above it occupied). Voxels next to a pixel without
// information, or beyond the outermost beams, are skipped rather than extrapolated. With sdf =
// r_image - d_voxel, voxels with d_voxel outside [min_ray_m, max_ray_m] or sdf < -truncation are
// skipped; the others get the observation (min(sdf, truncation), w = K / max(d_voxel^2, 1)), where
// K = (v W_h / 2 pi)(v W_v / FoV_v) is the expected number of rays through a voxel of edge v at 1
// m. Pixels without a return read as max_ray_m + truncation (they clear free space) when the scan
// has at least min_returns_fraction_for_clearing of its nominal points.
//
// Deintegrate() applies exactly the same integer observations with the opposite sign, so it is
// an exact inverse (voxels.h). Blocks are split over threads, each block owned by one thread,
// and every voxel's update is a pure function of the image, the pose and the voxel: the result
// does not depend on the thread count or scheduling.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/config.h"
#include "glocal/common/transform.h"
#include "glocal/voxel/voxels.h"

namespace glocal::voxel {

struct ProjectiveIntegratorConfig {
  int32_t rows = 32;
  int32_t columns = 200;
  double vertical_fov_deg = 45.0;
  double min_ray_m = 1.0;
  double max_ray_m = 10.0;
  double truncation_m = 0.6;
  double discontinuity_range_fraction = 0.2;
  bool clear_missing_returns = true;
  double min_returns_fraction_for_clearing = 0.7;
  int32_t threads = 2;

  template <class V>
  void VisitFields(V& v) {
    v("rows", rows, "range image rows: the lidar's beams, evenly over the vertical field of view");
    v("columns", columns, "range image columns: azimuths, evenly over 360 deg");
    v("vertical_fov_deg", vertical_fov_deg, "vertical field of view, centred on the horizon");
    v("min_ray_m", min_ray_m, "returns and voxels closer than this are ignored");
    v("max_ray_m", max_ray_m, "returns and voxels farther than this are ignored");
    v("truncation_m", truncation_m, "TSDF truncation distance");
    v("discontinuity_range_fraction", discontinuity_range_fraction,
      "neighbouring pixels closer by more than this fraction of range (and half a truncation) "
      "mark a depth edge: the closest one is used instead of interpolating");
    v("clear_missing_returns", clear_missing_returns,
      "pixels without a return clear free space up to max_ray_m");
    v("min_returns_fraction_for_clearing", min_returns_fraction_for_clearing,
      "missing returns clear only if the scan has at least this fraction of rows x columns");
    v("threads", threads, "integration threads (results do not depend on it)");
  }
  void Validate(ConfigErrors& e) const;
};

// A scan as the integrator sees it: ranges per pixel, row-major (row * columns + column), row 0
// at the lowest elevation, column 0 at azimuth 0 (+x), azimuths counter-clockwise.
struct RangeImage {
  int32_t rows = 0;
  int32_t columns = 0;
  // Per pixel: the minimum range of its points; max_ray_m + truncation_m for a pixel without a
  // return that clears free space; kInvalid for one that tells nothing (no return and no
  // clearing, or a point closer than min_ray_m).
  std::vector<float> range_m;
  bool clears = false;  // missing returns clear free space (enough points returned)

  static constexpr float kInvalid = 0.0f;
  float at(int32_t row, int32_t column) const { return range_m[row * columns + column]; }
};

struct RangeImageStats {
  uint32_t points = 0;      // points given
  uint32_t non_finite = 0;  // dropped: NaN or infinite coordinates
  uint32_t too_close = 0;   // closer than min_ray_m: their pixel becomes unusable (no clearing
                            // through an obstacle the integrator cannot place)
  uint32_t out_of_fov = 0;  // dropped: elevation outside the image
  uint32_t pixels_with_return = 0;
};

// What one integration changed: the blocks that received observations (IndexLess order) and
// how many voxel observations were added or removed.
struct IntegrationResult {
  std::vector<BlockIndex> blocks;
  uint64_t voxel_updates = 0;
};

class ProjectiveIntegrator {
 public:
  // The config must be valid (ValidateConfig); an invalid one aborts with its errors.
  explicit ProjectiveIntegrator(const ProjectiveIntegratorConfig& config);

  const ProjectiveIntegratorConfig& config() const { return config_; }

  // Builds the range image of points given in the sensor frame.
  RangeImage MakeRangeImage(std::span<const Eigen::Vector3f> points_S,
                            RangeImageStats* stats = nullptr) const;

  // The blocks of `grid` that rays of the image at pose T_L_S (sensor in the layer frame L)
  // cross up to their return + truncation (max_ray_m + truncation for clearing pixels), in
  // IndexLess order.
  std::vector<BlockIndex> TouchedBlocks(const RangeImage& image, const Transform& T_L_S,
                                        const Grid& grid) const;

  // Adds the scan's observations to the given blocks (allocated if absent; `blocks` as returned
  // by TouchedBlocks for the same image, pose and grid). Touched blocks that end up with no
  // observed voxel are not kept.
  IntegrationResult Integrate(const RangeImage& image, const Transform& T_L_S,
                              std::vector<BlockIndex> blocks, TsdfLayer& layer) const;
  // Removes the observations again, given the blocks Integrate reported (IntegrationResult::
  // blocks; each must still exist): the exact inverse of Integrate with the same image and pose.
  // Blocks left with no observed voxel are freed.
  IntegrationResult Deintegrate(const RangeImage& image, const Transform& T_L_S,
                                std::vector<BlockIndex> blocks, TsdfLayer& layer) const;

  // Convenience: image, touched blocks and integration in one call.
  IntegrationResult IntegrateScan(std::span<const Eigen::Vector3f> points_S, const Transform& T_L_S,
                                  TsdfLayer& layer) const;

  // The weight constant K of the voxel size (see above).
  double WeightConstant(double voxel_size_m) const;

 private:
  IntegrationResult Apply(const RangeImage& image, const Transform& T_L_S,
                          std::vector<BlockIndex> blocks, TsdfLayer& layer, int sign) const;

  ProjectiveIntegratorConfig config_;
  double elevation_min_rad_;
  double elevation_step_rad_;
  double azimuth_step_rad_;
  std::vector<Eigen::Vector3d> directions_S_;  // pixel centres' unit rays, row-major
};

}  // namespace glocal::voxel
