#pragma once

// The topics of the graph (DESIGN.md §2), named once. Topics that ROS 2 tools read carry ROS 2's
// DDS prefix `rt/` and ROS-compatible types; the others are glocal's own.
namespace glocal::topics {

// sim (lockstep barrier): see lockstep.h.

// sensing
inline constexpr char kLidarScan[] =
    "glocal/sensing/lidar_scan";                                  // glocal_msgs::sensing::LidarScan
inline constexpr char kLidarPoints[] = "rt/glocal/lidar/points";  // sensor_msgs/PointCloud2 view
inline constexpr char kOdometry[] = "rt/glocal/odometry";         // nav_msgs/Odometry
inline constexpr char kRoute[] = "rt/glocal/sensing/route";       // nav_msgs/Path, odometry frame
// Ground truth: for the evaluation only, no other component may subscribe.
inline constexpr char kGroundTruth[] = "glocal/sensing/ground_truth";  // GroundTruth, every tick
inline constexpr char kScanTruth[] = "glocal/sensing/scan_truth";      // ScanTruth, every scan
inline constexpr char kCollision[] = "glocal/sensing/collision";
inline constexpr char kLoopClosure[] = "glocal/sensing/loop_closure";

// sliding window
inline constexpr char kWindowTsdf[] = "glocal/sliding_window/tsdf";
inline constexpr char kWindowEsdf[] = "glocal/sliding_window/esdf";
inline constexpr char kSubmap[] = "glocal/sliding_window/submap";
inline constexpr char kSubmapBlocks[] = "glocal/sliding_window/submap_blocks";

// submaps
inline constexpr char kSubmapPoses[] = "glocal/submaps/poses";
inline constexpr char kLocalAreaTsdf[] = "glocal/submaps/local_area_tsdf";

// frontiers
inline constexpr char kFrontierSet[] = "glocal/frontiers/frontiers";
inline constexpr char kGlobalPathRequest[] = "glocal/frontiers/path_request";
inline constexpr char kGlobalPathResponse[] = "glocal/frontiers/path_response";

// planning
inline constexpr char kCommand[] = "glocal/planning/command";
inline constexpr char kPlannerStatus[] = "glocal/planning/status";
inline constexpr char kPlannedPath[] = "rt/glocal/planning/path";  // nav_msgs/Path

// evaluation
inline constexpr char kProgress[] = "glocal/evaluation/progress";

}  // namespace glocal::topics
