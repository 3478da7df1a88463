// Every wire type of idl/glocal_msgs/*.idl and idl/ros/*.idl makes a round trip between two real
// processes over loopback DDS: this process publishes a sample with distinctive values on
// roundtrip/<type>, the echo process (this executable started with --echo) republishes what it
// receives on roundtrip/<type>/echo, and the echo must equal what was sent (operator==, i.e.
// field by field). The 4 MB block batches use the copying Subscriber.

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <stop_token>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "glocal/transport/participant.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/shutdown.h"
#include "glocal/transport/subscriber.h"
#include "glocal_msgs/commonPubSubTypes.h"
#include "glocal_msgs/evaluationPubSubTypes.h"
#include "glocal_msgs/frontiersPubSubTypes.h"
#include "glocal_msgs/mappingPubSubTypes.h"
#include "glocal_msgs/planningPubSubTypes.h"
#include "glocal_msgs/sensingPubSubTypes.h"
#include "glocal_msgs/simPubSubTypes.h"
#include "glocal_msgs/submapsPubSubTypes.h"
#include "ros/builtin_interfacesPubSubTypes.h"
#include "ros/geometry_msgsPubSubTypes.h"
#include "ros/nav_msgsPubSubTypes.h"
#include "ros/sensor_msgsPubSubTypes.h"
#include "ros/std_msgsPubSubTypes.h"

extern char** environ;

namespace glocal::transport {
namespace {

namespace gc = glocal_msgs::common;
namespace gm = glocal_msgs;
namespace rb = builtin_interfaces::msg::dds_;
namespace rs = std_msgs::msg::dds_;
namespace rg = geometry_msgs::msg::dds_;
namespace rn = nav_msgs::msg::dds_;
namespace rsm = sensor_msgs::msg::dds_;

// ---- distinctive values: every field gets a different, exactly representable value --------

double D(int s, int k) { return static_cast<double>(s) * 1000.0 + k + 0.125 * (k % 8) - 7.0; }
float F(int s, int k) {
  return static_cast<float>(s) * 0.5f + static_cast<float>(k % 4096) * 0.25f - 3.0f;
}

void Fill(gc::Time& m, int s) { m.nanoseconds(1'700'000'000'123'456'789LL + s); }
void Fill(gc::Header& m, int s) {
  Fill(m.stamp(), s);
  m.frame(static_cast<uint8_t>(1 + s % 4));
  m.frame_index(static_cast<uint32_t>(40000 + s));
  m.seq(0xFEDCBA9876543210ULL + static_cast<uint64_t>(s));
}
void Fill(gc::Vector3& m, int s) {
  m.x(D(s, 1));
  m.y(D(s, 2));
  m.z(D(s, 3));
}
void Fill(gc::Quaternion& m, int s) {
  m.w(0.5 + s * 1e-3);
  m.x(-0.5 + s * 1e-3);
  m.y(0.25);
  m.z(-0.75);
}
void Fill(gc::Pose3& m, int s) {
  Fill(m.position(), s);
  Fill(m.orientation(), s + 1);
}
void Fill(gc::Pose4Dof& m, int s) {
  m.x(D(s, 4));
  m.y(D(s, 5));
  m.z(D(s, 6));
  m.yaw(-3.0 + 0.001 * s);
}

void Fill(gm::sim::Clock& m, int s) {
  m.step(123456789ULL + static_cast<uint64_t>(s));
  Fill(m.time(), s);
  Fill(m.step_period(), s + 9);
  m.mode(gm::sim::MODE_REALTIME);
  m.stop(true);
  m.end_reason("collision at step " + std::to_string(s) + std::string(200, 'r'));
  m.ended_by("sensing_" + std::to_string(s));
}
void Fill(gm::sim::StepDone& m, int s) {
  m.member("sliding_window_" + std::to_string(s) + std::string(40, 'w'));  // 56+ of 64 chars
  m.step(987654321ULL + static_cast<uint64_t>(s));
  m.end_run(true);
  m.end_reason("route complete " + std::to_string(s));
}
void Fill(gm::sim::EndpointStatus& m, int s) {
  m.topic("glocal_msgs/window/tsdf_blocks/" + std::to_string(s));
  m.is_writer(true);
  m.matched(-(s + 3));
}
void Fill(gm::sim::MemberStatus& m, int s) {
  m.member("planning_" + std::to_string(s));
  m.pid(31337 + s);
  m.ready(true);
  for (int i = 0; i < 64; ++i) {  // the bound: 64 endpoints
    gm::sim::EndpointStatus e;
    Fill(e, s * 100 + i);
    e.is_writer(i % 2 == 0);
    m.endpoints().push_back(e);
  }
}

void Fill(gm::sensing::LidarScan& m, int s) {
  Fill(m.header(), s);
  Fill(m.T_O_S(), s + 1);
  m.num_points(gm::sensing::kMaxLidarPoints - 3);
  for (size_t i = 0; i < m.x().size(); ++i) {
    const int k = static_cast<int>(i);
    m.x()[i] = F(s, k);
    m.y()[i] = F(s + 1, k + 7);
    m.z()[i] = F(s + 2, k + 13);
  }
}
void Fill(gm::sensing::Collision& m, int s) {
  Fill(m.header(), s);
  Fill(m.position_W(), s + 1);
  m.penetration_m(0.03125 + s);
  m.count(static_cast<uint32_t>(17 + s));
}
void Fill(gm::sensing::LoopClosure& m, int s) {
  Fill(m.header(), s);
  Fill(m.stamp_a(), s + 1);
  Fill(m.stamp_b(), s + 2);
  Fill(m.T_A_B(), s + 3);
  for (size_t i = 0; i < m.information().size(); ++i)
    m.information()[i] = D(s, static_cast<int>(i) + 10);
  Fill(m.T_B_S(), s + 4);
}
void Fill(gm::sensing::GroundTruth& m, int s) {
  Fill(m.header(), s);
  Fill(m.T_W_B(), s + 1);
  Fill(m.T_O_B(), s + 2);
  Fill(m.velocity_W(), s + 3);
  m.collisions(static_cast<uint32_t>(5 + s));
}
void Fill(gm::sensing::ScanTruth& m, int s) {
  Fill(m.header(), s);
  m.scan_seq(0xfedcba9876543210ULL + static_cast<uint64_t>(s));
  Fill(m.T_W_S(), s + 1);
}

template <class Batch>
void FillBatchCommon(Batch& m, int s) {
  Fill(m.header(), s);
  m.map_id(static_cast<uint32_t>(1000 + s));
  m.batch_index(static_cast<uint32_t>(3 + s));
  m.batch_count(static_cast<uint32_t>(9 + s));
  m.kind(gm::mapping::BATCH_REMOVE);
  m.update_seq(0x1234567890ULL + static_cast<uint64_t>(s));
  m.snapshot(s % 2 == 1);
  m.voxel_size_m(0.0625f);
  m.num_blocks(gm::mapping::kMaxBlocksPerBatch);
  for (size_t b = 0; b < m.block_x().size(); ++b) {
    const int k = static_cast<int>(b);
    m.block_x()[b] = -k - s;
    m.block_y()[b] = 2 * k + s;
    m.block_z()[b] = 100000 - k;
  }
  for (size_t v = 0; v < m.distance().size(); ++v) m.distance()[v] = F(s, static_cast<int>(v));
}
void Fill(gm::mapping::TsdfBlockBatch& m, int s) {
  FillBatchCommon(m, s);
  for (size_t v = 0; v < m.weight().size(); ++v) m.weight()[v] = F(s + 3, static_cast<int>(v) * 3);
  m.pose_version(static_cast<uint64_t>(1000003 * (s + 1)));
}
void Fill(gm::mapping::EsdfBlockBatch& m, int s) {
  FillBatchCommon(m, s);
  for (size_t v = 0; v < m.state().size(); ++v)
    m.state()[v] = static_cast<uint8_t>((v * 7 + static_cast<size_t>(s)) % 251);
  for (size_t v = 0; v < m.conservative_distance().size(); ++v)
    m.conservative_distance()[v] = F(s + 5, static_cast<int>(v) * 5);
}
void Fill(gm::mapping::Submap& m, int s) {
  Fill(m.header(), s);
  m.submap_id(static_cast<uint32_t>(77 + s));
  Fill(m.T_O_M(), s + 1);
  Fill(m.start(), s + 2);
  Fill(m.end(), s + 3);
  m.num_blocks(static_cast<uint32_t>(5000 + s));
  m.num_batches(static_cast<uint32_t>(40 + s));
  m.update_seq(static_cast<uint64_t>(900 + s));
  m.num_scans(gm::mapping::kMaxSubmapScans);
  for (size_t i = 0; i < m.T_O_S().size(); ++i) {
    Fill(m.scan_stamps()[i], s + static_cast<int>(i));
    Fill(m.T_O_S()[i], s + 2 * static_cast<int>(i));
  }
}

void Fill(gm::submaps::SubmapPose& m, int s) {
  m.submap_id(static_cast<uint32_t>(500 + s));
  Fill(m.T_O_M(), s);
}
void Fill(gm::submaps::SubmapPoses& m, int s) {
  Fill(m.header(), s);
  m.version(0xABCDEF0123ULL + static_cast<uint64_t>(s));
  for (int i = 0; i < 300; ++i) {
    gm::submaps::SubmapPose p;
    Fill(p, s * 1000 + i);
    m.poses().push_back(p);
  }
}

void Fill(gm::frontiers::AnchoredPoint& m, int s) {
  m.submap_id(static_cast<uint32_t>(60 + s));
  Fill(m.position_M(), s);
}
void Fill(gm::frontiers::Frontier& m, int s) {
  m.frontier_id(static_cast<uint32_t>(9000 + s));
  Fill(m.centroid(), s + 1);
  m.num_voxels(static_cast<uint32_t>(321 + s));
}
void Fill(gm::frontiers::FrontierSet& m, int s) {
  Fill(m.header(), s);
  m.submap_poses_version(42ULL + static_cast<uint64_t>(s));
  for (int i = 0; i < 150; ++i) {
    gm::frontiers::Frontier f;
    Fill(f, s * 1000 + i);
    m.frontiers().push_back(f);
  }
}
void Fill(gm::frontiers::GlobalPathRequest& m, int s) {
  Fill(m.header(), s);
  m.request_id(555ULL + static_cast<uint64_t>(s));
  Fill(m.start_O(), s + 1);
  m.to_closest_frontier(true);
  Fill(m.goal_O(), s + 2);
}
void Fill(gm::frontiers::GlobalPathResponse& m, int s) {
  Fill(m.header(), s);
  m.request_id(556ULL + static_cast<uint64_t>(s));
  m.status(gm::frontiers::PATH_UNREACHABLE);
  m.reason("no collision-free path: skeleton of submap " + std::to_string(s) + " is disconnected");
  m.frontier_id(static_cast<uint32_t>(12 + s));
  for (int i = 0; i < 80; ++i) {
    gm::frontiers::AnchoredPoint p;
    Fill(p, s * 1000 + i);
    m.waypoints().push_back(p);
  }
}

void Fill(gm::planning::Command& m, int s) {
  Fill(m.header(), s);
  Fill(m.target_O(), s + 1);
  m.max_speed_mps(0.875 + s);
  m.hold(true);
}
void Fill(gm::planning::Status& m, int s) {
  Fill(m.header(), s);
  m.state(gm::planning::STATE_FAILED);
  m.reason("collision guard: ESDF distance 0.05 m below 0.3 m (" + std::to_string(s) + ")");
  m.local_plans(1234ULL + static_cast<uint64_t>(s));
  m.global_plans(56ULL + static_cast<uint64_t>(s));
}

void Fill(gm::evaluation::Progress& m, int s) {
  Fill(m.header(), s);
  m.explored_volume_m3(D(s, 20));
  m.coverage(0.6875);
  m.distance_travelled_m(D(s, 21));
  m.position_error_m(D(s, 22) * 1e-3);
  m.collisions(static_cast<uint32_t>(2 + s));
}

void Fill(rb::Time_& m, int s) {
  m.sec(-1'234'567 - s);
  m.nanosec(999'999'000u + static_cast<uint32_t>(s));
}
void Fill(rs::Header_& m, int s) {
  Fill(m.stamp(), s);
  m.frame_id("odom_" + std::to_string(s));
}
void Fill(rg::Point_& m, int s) {
  m.x(D(s, 30));
  m.y(D(s, 31));
  m.z(D(s, 32));
}
void Fill(rg::Vector3_& m, int s) {
  m.x(D(s, 33));
  m.y(D(s, 34));
  m.z(D(s, 35));
}
void Fill(rg::Quaternion_& m, int s) {
  m.x(0.125 + s * 1e-3);
  m.y(-0.25);
  m.z(0.375);
  m.w(0.875);
}
void Fill(rg::Pose_& m, int s) {
  Fill(m.position(), s);
  Fill(m.orientation(), s + 1);
}
void Fill(rg::PoseStamped_& m, int s) {
  Fill(m.header(), s);
  Fill(m.pose(), s + 1);
}
void Fill(rg::PoseWithCovariance_& m, int s) {
  Fill(m.pose(), s);
  for (size_t i = 0; i < m.covariance().size(); ++i)
    m.covariance()[i] = D(s, 40 + static_cast<int>(i));
}
void Fill(rg::Twist_& m, int s) {
  Fill(m.linear(), s);
  Fill(m.angular(), s + 1);
}
void Fill(rg::TwistWithCovariance_& m, int s) {
  Fill(m.twist(), s);
  for (size_t i = 0; i < m.covariance().size(); ++i)
    m.covariance()[i] = -D(s, 80 + static_cast<int>(i));
}
void Fill(rn::Odometry_& m, int s) {
  Fill(m.header(), s);
  m.child_frame_id("base_link_" + std::to_string(s));
  Fill(m.pose(), s + 1);
  Fill(m.twist(), s + 2);
}
void Fill(rn::Path_& m, int s) {
  Fill(m.header(), s);
  for (int i = 0; i < 200; ++i) {
    rg::PoseStamped_ p;
    Fill(p, s * 1000 + i);
    m.poses().push_back(p);
  }
}
void Fill(rsm::PointField_& m, int s) {
  m.name("intensity_" + std::to_string(s));
  m.offset(static_cast<uint32_t>(12 + s));
  m.datatype(sensor_msgs::msg::PointField_Constants::FLOAT64);
  m.count(static_cast<uint32_t>(3 + s));
}
void Fill(rsm::PointCloud2_& m, int s) {
  Fill(m.header(), s);
  m.height(2);
  m.width(1000);
  for (int i = 0; i < 4; ++i) {
    rsm::PointField_ f;
    Fill(f, s + i);
    m.fields().push_back(f);
  }
  m.is_bigendian(true);
  m.point_step(16);
  m.row_step(16000);
  m.data().resize(32000);
  for (size_t i = 0; i < m.data().size(); ++i)
    m.data()[i] = static_cast<uint8_t>((i * 31 + static_cast<size_t>(s)) % 256);
  m.is_dense(true);
}

// ---- the type list ----------------------------------------------------------------------

// X(PubSubType, idl file, IDL struct name, large)
#define GLOCAL_ROUNDTRIP_TYPES(X)                                                                 \
  X(gc::TimePubSubType, "glocal_msgs/common.idl", "Time", false)                                  \
  X(gc::HeaderPubSubType, "glocal_msgs/common.idl", "Header", false)                              \
  X(gc::Vector3PubSubType, "glocal_msgs/common.idl", "Vector3", false)                            \
  X(gc::QuaternionPubSubType, "glocal_msgs/common.idl", "Quaternion", false)                      \
  X(gc::Pose3PubSubType, "glocal_msgs/common.idl", "Pose3", false)                                \
  X(gc::Pose4DofPubSubType, "glocal_msgs/common.idl", "Pose4Dof", false)                          \
  X(gm::sim::ClockPubSubType, "glocal_msgs/sim.idl", "Clock", false)                              \
  X(gm::sim::StepDonePubSubType, "glocal_msgs/sim.idl", "StepDone", false)                        \
  X(gm::sim::EndpointStatusPubSubType, "glocal_msgs/sim.idl", "EndpointStatus", false)            \
  X(gm::sim::MemberStatusPubSubType, "glocal_msgs/sim.idl", "MemberStatus", false)                \
  X(gm::sensing::LidarScanPubSubType, "glocal_msgs/sensing.idl", "LidarScan", true)               \
  X(gm::sensing::CollisionPubSubType, "glocal_msgs/sensing.idl", "Collision", false)              \
  X(gm::sensing::LoopClosurePubSubType, "glocal_msgs/sensing.idl", "LoopClosure", false)          \
  X(gm::sensing::GroundTruthPubSubType, "glocal_msgs/sensing.idl", "GroundTruth", false)          \
  X(gm::sensing::ScanTruthPubSubType, "glocal_msgs/sensing.idl", "ScanTruth", false)              \
  X(gm::mapping::TsdfBlockBatchPubSubType, "glocal_msgs/mapping.idl", "TsdfBlockBatch", true)     \
  X(gm::mapping::EsdfBlockBatchPubSubType, "glocal_msgs/mapping.idl", "EsdfBlockBatch", true)     \
  X(gm::mapping::SubmapPubSubType, "glocal_msgs/mapping.idl", "Submap", true)                     \
  X(gm::submaps::SubmapPosePubSubType, "glocal_msgs/submaps.idl", "SubmapPose", false)            \
  X(gm::submaps::SubmapPosesPubSubType, "glocal_msgs/submaps.idl", "SubmapPoses", false)          \
  X(gm::frontiers::AnchoredPointPubSubType, "glocal_msgs/frontiers.idl", "AnchoredPoint", false)  \
  X(gm::frontiers::FrontierPubSubType, "glocal_msgs/frontiers.idl", "Frontier", false)            \
  X(gm::frontiers::FrontierSetPubSubType, "glocal_msgs/frontiers.idl", "FrontierSet", false)      \
  X(gm::frontiers::GlobalPathRequestPubSubType, "glocal_msgs/frontiers.idl", "GlobalPathRequest", \
    false)                                                                                        \
  X(gm::frontiers::GlobalPathResponsePubSubType, "glocal_msgs/frontiers.idl",                     \
    "GlobalPathResponse", false)                                                                  \
  X(gm::planning::CommandPubSubType, "glocal_msgs/planning.idl", "Command", false)                \
  X(gm::planning::StatusPubSubType, "glocal_msgs/planning.idl", "Status", false)                  \
  X(gm::evaluation::ProgressPubSubType, "glocal_msgs/evaluation.idl", "Progress", false)          \
  X(rb::Time_PubSubType, "ros/builtin_interfaces.idl", "Time_", false)                            \
  X(rs::Header_PubSubType, "ros/std_msgs.idl", "Header_", false)                                  \
  X(rg::Point_PubSubType, "ros/geometry_msgs.idl", "Point_", false)                               \
  X(rg::Vector3_PubSubType, "ros/geometry_msgs.idl", "Vector3_", false)                           \
  X(rg::Quaternion_PubSubType, "ros/geometry_msgs.idl", "Quaternion_", false)                     \
  X(rg::Pose_PubSubType, "ros/geometry_msgs.idl", "Pose_", false)                                 \
  X(rg::PoseStamped_PubSubType, "ros/geometry_msgs.idl", "PoseStamped_", false)                   \
  X(rg::PoseWithCovariance_PubSubType, "ros/geometry_msgs.idl", "PoseWithCovariance_", false)     \
  X(rg::Twist_PubSubType, "ros/geometry_msgs.idl", "Twist_", false)                               \
  X(rg::TwistWithCovariance_PubSubType, "ros/geometry_msgs.idl", "TwistWithCovariance_", false)   \
  X(rn::Odometry_PubSubType, "ros/nav_msgs.idl", "Odometry_", false)                              \
  X(rn::Path_PubSubType, "ros/nav_msgs.idl", "Path_", false)                                      \
  X(rsm::PointField_PubSubType, "ros/sensor_msgs.idl", "PointField_", false)                      \
  X(rsm::PointCloud2_PubSubType, "ros/sensor_msgs.idl", "PointCloud2_", false)

std::string TopicOf(const std::string& idl, const std::string& type) {
  std::string stem = idl.substr(0, idl.size() - 4);  // drop ".idl"
  return "roundtrip/" + stem + "/" + type;
}

EndpointOptions StreamOptions(bool large) {
  EndpointOptions o;
  // Copies, not data-sharing: this test checks the wire format, and Fast DDS 2.9's data-sharing
  // reader hung here (see glocal_stream_copy in config/qos/glocal.xml).
  o.profile = "glocal_stream_copy";
  o.depth = large ? 2 : 8;
  o.lockstep = false;
  o.write_timeout = std::chrono::milliseconds(30000);
  return o;
}

template <class PubSubT>
SubscriberOptions<PubSubT> ReaderOptions(bool large) {
  SubscriberOptions<PubSubT> o;
  o.endpoint = StreamOptions(large);
  o.queue_capacity = large ? 2 : 16;
  return o;
}

// ---- the echo process -------------------------------------------------------------------

class EchoBase {
 public:
  virtual ~EchoBase() = default;
  virtual int Pump() = 0;  // echoes what arrived; returns how many
};

template <class PubSubT>
class Echo final : public EchoBase {
 public:
  static std::unique_ptr<EchoBase> Create(Participant& p, const std::string& topic, bool large) {
    auto e = std::make_unique<Echo>();
    auto sub = Subscriber<PubSubT>::Create(p, topic, ReaderOptions<PubSubT>(large));
    auto pub = Publisher<PubSubT>::Create(p, topic + "/echo", StreamOptions(large));
    if (!sub.ok() || !pub.ok()) {
      std::cerr << "echo: cannot create endpoints for " << topic << ": " << sub.reason()
                << pub.reason() << std::endl;
      std::exit(3);
    }
    e->pub_ = std::move(pub).value();
    e->sub_ = std::move(sub).value();
    return e;
  }
  ~Echo() override {
    sub_.reset();  // endpoints before the participant; the reader first
    pub_.reset();
  }
  int Pump() override {
    int n = 0;
    for (auto& m : sub_->TakeAll()) {
      if (Status s = pub_->Write(*m); !s.ok()) std::cerr << "echo: " << s.reason() << std::endl;
      ++n;
    }
    return n;
  }

 private:
  std::unique_ptr<Publisher<PubSubT>> pub_;
  std::unique_ptr<Subscriber<PubSubT>> sub_;
};

int RunEcho() {
  std::stop_source& stop = StopOnSignals();
  const pid_t parent = getppid();
  int rc = 0;
  {
    auto participant = Participant::Create({.name = "roundtrip_echo"});
    if (!participant.ok()) {
      std::cerr << "echo: " << participant.reason() << std::endl;
      return 2;
    }
    std::vector<std::unique_ptr<EchoBase>> echoes;
#define GLOCAL_ROUNDTRIP_ECHO(T, IDL, NAME, LARGE) \
  echoes.push_back(Echo<T>::Create(**participant, TopicOf(IDL, NAME), LARGE));
    GLOCAL_ROUNDTRIP_TYPES(GLOCAL_ROUNDTRIP_ECHO)
#undef GLOCAL_ROUNDTRIP_ECHO
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(10);
    while (!stop.stop_requested()) {
      if (getppid() != parent || std::chrono::steady_clock::now() > give_up) {
        std::cerr << "echo: parent gone or time is up, leaving" << std::endl;
        rc = 4;
        break;
      }
      int n = 0;
      for (auto& e : echoes) n += e->Pump();
      if (n == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    echoes.clear();
  }
  return rc;
}

// ---- the test process -------------------------------------------------------------------

struct Case {
  std::string idl;
  std::string type;
  bool large = false;
  std::function<void(Participant&, const Case&)> run;
};

template <class PubSubT>
void RunRoundTrip(Participant& participant, const Case& c) {
  using Message = typename PubSubT::type;
  const std::string topic = TopicOf(c.idl, c.type);
  auto pub = Publisher<PubSubT>::Create(participant, topic, StreamOptions(c.large));
  ASSERT_TRUE(pub.ok()) << pub.reason();
  auto sub =
      Subscriber<PubSubT>::Create(participant, topic + "/echo", ReaderOptions<PubSubT>(c.large));
  ASSERT_TRUE(sub.ok()) << sub.reason();

  auto sent = std::make_unique<Message>();  // big ones must live on the heap
  Fill(*sent, 7);
  {
    auto blank = std::make_unique<Message>();
    ASSERT_FALSE(*sent == *blank) << "the sample is not distinctive";
  }

  const auto match_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (((*pub)->matched_readers() < 1 || (*sub)->matched_writers() < 1) &&
         std::chrono::steady_clock::now() < match_deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_GE((*pub)->matched_readers(), 1) << topic << ": the echo's reader never matched";
  ASSERT_GE((*sub)->matched_writers(), 1) << topic << ": the echo's writer never matched";

  // Matching is seen at different times on each side; a sample written while the echo's writer
  // has not yet matched our reader is not delivered (VOLATILE), so resend until an echo arrives.
  std::vector<std::unique_ptr<Message>> echoes;
  int attempts = 0;
  for (; attempts < 10 && echoes.empty(); ++attempts) {
    Status s = (*pub)->Write(*sent);
    ASSERT_TRUE(s.ok()) << s.reason();
    if (auto first = (*sub)->WaitTake(std::chrono::seconds(attempts < 2 ? 3 : 10))) {
      echoes.push_back(std::move(first));
      for (auto& more : (*sub)->TakeAll()) echoes.push_back(std::move(more));
    }
  }
  ASSERT_FALSE(echoes.empty()) << topic << ": no echo after " << attempts << " attempt(s)";
  EXPECT_TRUE(*echoes.front() == *sent) << topic << ": the echo differs from the sample sent";
  // Duplicate echoes of resends must be equal too.
  for (size_t i = 1; i < echoes.size(); ++i)
    EXPECT_TRUE(*echoes[i] == *sent) << topic << ": echo " << i;
  const QueueStats stats = (*sub)->stats();
  EXPECT_EQ(stats.dropped_invalid, 0u);
  sub->reset();
  pub->reset();
}

std::vector<Case> AllCases() {
  std::vector<Case> cases;
#define GLOCAL_ROUNDTRIP_CASE(T, IDL, NAME, LARGE) \
  cases.push_back(                                 \
      Case{IDL, NAME, LARGE, [](Participant& p, const Case& c) { RunRoundTrip<T>(p, c); }});
  GLOCAL_ROUNDTRIP_TYPES(GLOCAL_ROUNDTRIP_CASE)
#undef GLOCAL_ROUNDTRIP_CASE
  return cases;
}

class RoundTrip : public ::testing::TestWithParam<Case> {
 public:
  static void SetUpTestSuite() {
    std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
    std::string flag = "--echo";
    char* argv[] = {self.data(), flag.data(), nullptr};
    ASSERT_EQ(posix_spawn(&echo_pid_, self.c_str(), nullptr, nullptr, argv, environ), 0);
    auto p = Participant::Create({.name = "roundtrip_sender"});
    ASSERT_TRUE(p.ok()) << p.reason();
    participant_ = std::move(p).value();
  }
  static void TearDownTestSuite() {
    participant_.reset();
    if (echo_pid_ > 0) {
      kill(echo_pid_, SIGTERM);
      int status = 0;
      bool exited = false;
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
      while (!(exited = waitpid(echo_pid_, &status, WNOHANG) == echo_pid_) &&
             std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      if (!exited) {
        ADD_FAILURE() << "the echo process hung on SIGTERM; killed";
        kill(echo_pid_, SIGKILL);
        waitpid(echo_pid_, &status, 0);
        CleanShmLeftovers({echo_pid_});
      } else {
        EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
            << "the echo process did not exit cleanly, status " << status;
      }
      echo_pid_ = 0;
    }
  }

 protected:
  static inline pid_t echo_pid_ = 0;
  static inline std::unique_ptr<Participant> participant_;
};

// A case takes seconds; one that hangs (a data-sharing reader's deletion did, inside Fast DDS,
// before this test moved to glocal_stream_copy) is reported with every thread's stack and ends
// the test long before ctest's timeout would.
class HangWatchdog {
 public:
  explicit HangWatchdog(std::string what, std::chrono::seconds limit)
      : thread_([what = std::move(what), limit](std::stop_token stop) {
          std::mutex m;
          std::condition_variable_any cv;
          std::unique_lock lock(m);
          if (cv.wait_for(lock, stop, limit, [] { return false; }) || stop.stop_requested()) return;
          std::cerr << what << ": still running after " << limit.count()
                    << " s; the stacks of this process:" << std::endl;
          const std::string gdb = "gdb -p " + std::to_string(getpid()) +
                                  " -batch -ex 'thread apply all bt' 1>&2 2>/dev/null";
          if (std::system(gdb.c_str()) != 0) std::cerr << "(gdb failed)" << std::endl;
          std::abort();
        }) {}

 private:
  std::jthread thread_;
};

TEST_P(RoundTrip, EchoEqualsSample) {
  ASSERT_NE(participant_, nullptr);
  HangWatchdog watchdog(GetParam().idl + " " + GetParam().type, std::chrono::seconds(180));
  GetParam().run(*participant_, GetParam());
}

INSTANTIATE_TEST_SUITE_P(AllWireTypes, RoundTrip, ::testing::ValuesIn(AllCases()),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                           std::string name =
                               param_info.param.idl.substr(0, param_info.param.idl.find('/')) +
                               "_" + param_info.param.type;
                           for (char& ch : name) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return name;
                         });

// Every struct declared in the IDL is in the list above (a new type must get a round trip).
TEST(RoundTripCoverage, EveryIdlStructIsCovered) {
  std::set<std::string> covered;
  for (const Case& c : AllCases()) {
    covered.insert(c.idl.substr(0, c.idl.find('/')) + "/" +
                   std::filesystem::path(c.idl).filename().string() + ":" + c.type);
  }
  const std::filesystem::path root = GLOCAL_IDL_ROOT;
  const std::string glocal_dir = "glocal_msgs";
  ASSERT_TRUE(std::filesystem::is_directory(root / glocal_dir)) << root / glocal_dir;
  const std::regex struct_re(R"(\bstruct\s+([A-Za-z_][A-Za-z0-9_]*)\s*\{)");
  int found = 0;
  for (const std::string& sub : {glocal_dir, std::string("ros")}) {
    for (const auto& entry : std::filesystem::directory_iterator(root / sub)) {
      if (entry.path().extension() != ".idl") continue;
      std::ifstream in(entry.path());
      std::stringstream text;
      text << in.rdbuf();
      const std::string idl =
          (sub == "ros" ? "ros/" : "glocal_msgs/") + entry.path().filename().string();
      const std::string s = text.str();
      for (auto it = std::sregex_iterator(s.begin(), s.end(), struct_re);
           it != std::sregex_iterator(); ++it) {
        ++found;
        EXPECT_TRUE(covered.count(idl + ":" + (*it)[1].str()) == 1)
            << idl << " struct " << (*it)[1].str() << " has no round trip in roundtrip_test.cc";
      }
    }
  }
  EXPECT_EQ(found, static_cast<int>(covered.size())) << "the type list names structs the IDL lacks";
}

}  // namespace
}  // namespace glocal::transport

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "--echo") == 0) return glocal::transport::RunEcho();
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
