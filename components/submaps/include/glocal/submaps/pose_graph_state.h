#pragma once

// What the pose graph is, as data: its nodes' estimates, its accepted loop closures and the
// closures still waiting for their submap. The PoseGraph exports and restores the first two, the
// GlobalMap adds the waiting ones; persistence writes and reads it; registration and odometry
// edges are not part of it because they are rebuilt from the submaps themselves.

#include <cstdint>
#include <map>
#include <vector>

#include <Eigen/Core>

#include "glocal/common/time.h"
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

// A place-recognition result: the body's relative pose between two past times.
struct LoopClosureInput {
  SimTime stamp_a;
  SimTime stamp_b;
  Pose4Dof T_Ba_Bb;
  Eigen::Matrix4d information = Eigen::Matrix4d::Identity();
  Transform T_B_S = Transform::Identity();  // the lidar mount
  SimTime received;                         // when it arrived (for the wait for its submap)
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
  // nodes[0, this) have estimates from an optimization; later ones are chained on them by
  // odometry (a restored graph then knows that the next optimization has new nodes).
  uint32_t nodes_optimized = 0;
  // Closures received whose newer stamp lies beyond the newest submap: the global map maps them
  // to submaps when those arrive (arrival order). Not part of the PoseGraph itself.
  std::vector<LoopClosureInput> waiting_closures;
};

// The nodes' poses in the odometry frame, robocentric (reference §3.4):
// T_O_Mi = T_O_last * T_I_last^-1 * T_I_Mi, so the newest submap keeps its odometry pose exactly
// and the current odometry never jumps. Empty for a graph without nodes.
std::map<uint32_t, Pose4Dof> PosesInOdometry(const PoseGraphState& state);

}  // namespace glocal::submaps
