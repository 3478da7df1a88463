/* The known values of the ROS 2 interop test, shared by the glocal (C++) publisher and the
 * Cyclone DDS (C) reader. Plain C so both languages compute them identically. */
#ifndef GLOCAL_TESTS_ROS_INTEROP_VALUES_H
#define GLOCAL_TESTS_ROS_INTEROP_VALUES_H

#include <stdint.h>

#define INTEROP_TOPIC_ODOMETRY "rt/glocal/odometry"
#define INTEROP_TOPIC_PATH "rt/glocal/planning/path"
#define INTEROP_TOPIC_GROUND_TRUTH "rt/glocal/ground_truth/pose"
#define INTEROP_TOPIC_POINTS "rt/glocal/lidar/points"

/* nav_msgs/Odometry */
#define INTEROP_ODOM_SEC 1700000123
#define INTEROP_ODOM_NANOSEC 456789012u
#define INTEROP_ODOM_FRAME "odom"
#define INTEROP_ODOM_CHILD_FRAME "base_link"
#define INTEROP_ODOM_PX 1.25
#define INTEROP_ODOM_PY (-2.5)
#define INTEROP_ODOM_PZ 3.75
#define INTEROP_ODOM_QX 0.125
#define INTEROP_ODOM_QY (-0.25)
#define INTEROP_ODOM_QZ 0.5
#define INTEROP_ODOM_QW 0.8
#define INTEROP_ODOM_VX 0.9
#define INTEROP_ODOM_VY (-0.1)
#define INTEROP_ODOM_VZ 0.05
#define INTEROP_ODOM_WX 0.01
#define INTEROP_ODOM_WY (-0.02)
#define INTEROP_ODOM_WZ 0.3
static inline double InteropPoseCovariance(int i) { return 0.001 * (double)(i + 1); }
static inline double InteropTwistCovariance(int i) { return -0.5 + 0.03125 * (double)i; }

/* nav_msgs/Path */
#define INTEROP_PATH_SEC 42
#define INTEROP_PATH_NANOSEC 999999999u
#define INTEROP_PATH_FRAME "map"
#define INTEROP_PATH_POSES 17
static inline double InteropPathX(int k) { return 0.5 * (double)k; }
static inline double InteropPathY(int k) { return -1.0 + 0.25 * (double)k; }
static inline double InteropPathZ(int k) { return 2.0 + 0.0625 * (double)k; }
static inline double InteropPathQz(int k) { return 0.01 * (double)k; }
static inline double InteropPathQw(int k) { return 1.0 - 0.001 * (double)k; }
static inline int32_t InteropPathStampSec(int k) { return 42 + k; }
static inline uint32_t InteropPathStampNanosec(int k) { return 1000u * (uint32_t)k + 7u; }
#define INTEROP_PATH_POSE_FRAME "odom"

/* geometry_msgs/PoseStamped (ground truth) */
#define INTEROP_GT_SEC (-3)
#define INTEROP_GT_NANOSEC 1u
#define INTEROP_GT_FRAME "world"
#define INTEROP_GT_PX (-10.5)
#define INTEROP_GT_PY 20.25
#define INTEROP_GT_PZ 1e-3
#define INTEROP_GT_QX 0.0
#define INTEROP_GT_QY 0.0
#define INTEROP_GT_QZ 0.70710678118654752
#define INTEROP_GT_QW 0.70710678118654752

/* sensor_msgs/PointCloud2: x, y, z FLOAT32, one row */
#define INTEROP_CLOUD_SEC 7
#define INTEROP_CLOUD_NANOSEC 500000000u
#define INTEROP_CLOUD_FRAME "lidar"
#define INTEROP_CLOUD_POINTS 321
#define INTEROP_CLOUD_POINT_STEP 12u
#define INTEROP_FLOAT32 7 /* sensor_msgs::msg::PointField_Constants::FLOAT32 */
static inline float InteropCloudX(int i) { return 0.01f * (float)i; }
static inline float InteropCloudY(int i) { return -5.0f + 0.03125f * (float)i; }
static inline float InteropCloudZ(int i) { return (float)(i % 7) - 3.5f; }

/* The reader's last line when every value matched. */
#define INTEROP_ALL_OK "INTEROP ALL OK"

#endif
