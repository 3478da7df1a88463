#pragma once

// What the pose graph is, as data: its nodes' estimates and its accepted loop closures. The
// PoseGraph exports and restores it; persistence writes and reads it; registration and odometry
// edges are not part of it because they are rebuilt from the submaps themselves.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/transform.h"

namespace glocal::submaps {

// A relative-pose measurement between two submaps: T_a_b = T_I_Ma^-1 * T_I_Mb (4-DoF), with the
// information matrix of its (x, y, z, yaw) error.
struct RelativePoseEdge {
  uint32_t id_a = 0;
  uint32_t id_b = 0;
  Pose4Dof T_a_b;
  Eigen::Matrix4d information = Eigen::Matrix4d::Identity();
};

struct PoseGraphState {
  // Increases with every change of the estimates (an optimization, a new node).
  uint64_t version = 0;
  struct Node {
    uint32_t id = 0;
    Pose4Dof T_O_M_odometry;  // the submap's pose at creation, as the sliding window gave it
    Pose4Dof T_I_M;           // current estimate in the graph's frame I (first node: fixed)
  };
  std::vector<Node> nodes;                      // id order
  std::vector<RelativePoseEdge> loop_closures;  // accepted ones, in arrival order
  // loop_closures[0, this) have been through an optimization (a restored graph then knows
  // whether the next one starts with the registration-free pre-optimization).
  uint32_t loop_closures_optimized = 0;
};

}  // namespace glocal::submaps
