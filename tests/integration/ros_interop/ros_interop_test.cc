// ROS 2 wire compatibility, proven by an independent DDS implementation: this (glocal, Fast DDS)
// process publishes nav_msgs/Odometry, nav_msgs/Path, geometry_msgs/PoseStamped and
// sensor_msgs/PointCloud2 with known values; a Cyclone DDS C program, whose types idlc generated
// from the same idl/ros/*.idl, reads one sample of each and checks every value.

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "../loopback/socket_audit.h"
#include "glocal/transport/participant.h"
#include "glocal/transport/publisher.h"
#include "interop_values.h"
#include "ros/geometry_msgsPubSubTypes.h"
#include "ros/nav_msgsPubSubTypes.h"
#include "ros/sensor_msgsPubSubTypes.h"

extern char** environ;

namespace glocal::transport {
namespace {

using nav_msgs::msg::dds_::Odometry_;
using nav_msgs::msg::dds_::Path_;
using geometry_msgs::msg::dds_::PoseStamped_;
using sensor_msgs::msg::dds_::PointCloud2_;

std_msgs::msg::dds_::Header_ MakeHeader(int32_t sec, uint32_t nanosec, const char* frame) {
  std_msgs::msg::dds_::Header_ h;
  h.stamp().sec(sec);
  h.stamp().nanosec(nanosec);
  h.frame_id(frame);
  return h;
}

Odometry_ MakeOdometry() {
  Odometry_ m;
  m.header(MakeHeader(INTEROP_ODOM_SEC, INTEROP_ODOM_NANOSEC, INTEROP_ODOM_FRAME));
  m.child_frame_id(INTEROP_ODOM_CHILD_FRAME);
  auto& pose = m.pose().pose();
  pose.position().x(INTEROP_ODOM_PX);
  pose.position().y(INTEROP_ODOM_PY);
  pose.position().z(INTEROP_ODOM_PZ);
  pose.orientation().x(INTEROP_ODOM_QX);
  pose.orientation().y(INTEROP_ODOM_QY);
  pose.orientation().z(INTEROP_ODOM_QZ);
  pose.orientation().w(INTEROP_ODOM_QW);
  auto& twist = m.twist().twist();
  twist.linear().x(INTEROP_ODOM_VX);
  twist.linear().y(INTEROP_ODOM_VY);
  twist.linear().z(INTEROP_ODOM_VZ);
  twist.angular().x(INTEROP_ODOM_WX);
  twist.angular().y(INTEROP_ODOM_WY);
  twist.angular().z(INTEROP_ODOM_WZ);
  for (int i = 0; i < 36; ++i) {
    m.pose().covariance()[static_cast<size_t>(i)] = InteropPoseCovariance(i);
    m.twist().covariance()[static_cast<size_t>(i)] = InteropTwistCovariance(i);
  }
  return m;
}

Path_ MakePath() {
  Path_ m;
  m.header(MakeHeader(INTEROP_PATH_SEC, INTEROP_PATH_NANOSEC, INTEROP_PATH_FRAME));
  for (int k = 0; k < INTEROP_PATH_POSES; ++k) {
    PoseStamped_ p;
    p.header(MakeHeader(InteropPathStampSec(k), InteropPathStampNanosec(k), INTEROP_PATH_POSE_FRAME));
    p.pose().position().x(InteropPathX(k));
    p.pose().position().y(InteropPathY(k));
    p.pose().position().z(InteropPathZ(k));
    p.pose().orientation().x(0.0);
    p.pose().orientation().y(0.0);
    p.pose().orientation().z(InteropPathQz(k));
    p.pose().orientation().w(InteropPathQw(k));
    m.poses().push_back(p);
  }
  return m;
}

PoseStamped_ MakeGroundTruth() {
  PoseStamped_ m;
  m.header(MakeHeader(INTEROP_GT_SEC, INTEROP_GT_NANOSEC, INTEROP_GT_FRAME));
  m.pose().position().x(INTEROP_GT_PX);
  m.pose().position().y(INTEROP_GT_PY);
  m.pose().position().z(INTEROP_GT_PZ);
  m.pose().orientation().x(INTEROP_GT_QX);
  m.pose().orientation().y(INTEROP_GT_QY);
  m.pose().orientation().z(INTEROP_GT_QZ);
  m.pose().orientation().w(INTEROP_GT_QW);
  return m;
}

PointCloud2_ MakeCloud() {
  PointCloud2_ m;
  m.header(MakeHeader(INTEROP_CLOUD_SEC, INTEROP_CLOUD_NANOSEC, INTEROP_CLOUD_FRAME));
  m.height(1);
  m.width(INTEROP_CLOUD_POINTS);
  const char* names[3] = {"x", "y", "z"};
  for (uint32_t f = 0; f < 3; ++f) {
    sensor_msgs::msg::dds_::PointField_ field;
    field.name(names[f]);
    field.offset(4 * f);
    field.datatype(sensor_msgs::msg::PointField_Constants::FLOAT32);
    field.count(1);
    m.fields().push_back(field);
  }
  static_assert(sensor_msgs::msg::PointField_Constants::FLOAT32 == INTEROP_FLOAT32);
  m.is_bigendian(false);  // this machine is little-endian, as is the data below
  m.point_step(INTEROP_CLOUD_POINT_STEP);
  m.row_step(INTEROP_CLOUD_POINT_STEP * INTEROP_CLOUD_POINTS);
  m.data().resize(static_cast<size_t>(INTEROP_CLOUD_POINT_STEP) * INTEROP_CLOUD_POINTS);
  for (int i = 0; i < INTEROP_CLOUD_POINTS; ++i) {
    const float xyz[3] = {InteropCloudX(i), InteropCloudY(i), InteropCloudZ(i)};
    std::memcpy(m.data().data() + static_cast<size_t>(i) * INTEROP_CLOUD_POINT_STEP, xyz, sizeof xyz);
  }
  m.is_dense(true);
  return m;
}

// Cyclone confined to the loopback interface: no multicast, unicast discovery to 127.0.0.1 over
// enough participant indices to reach every Fast DDS participant of the domain (Fast DDS
// probes ids 0..maxInitialPeersRange-1 = 47 the other way).
std::string CycloneConfig() {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="lo" /></Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <DontRoute>true</DontRoute>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>48</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1" /></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
)";
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "glocal_ros_interop_XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) {
      std::cerr << "mkdtemp failed: " << std::strerror(errno) << std::endl;
      std::abort();
    }
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

TEST(RosInterop, CycloneReadsGlocalRosTopics) {
  TempDir dir;
  const std::filesystem::path config = dir.path() / "cyclonedds.xml";
  std::ofstream(config) << CycloneConfig();
  const std::filesystem::path log = dir.path() / "cyclone_reader.log";

  // Start the reader first (before any DDS thread exists in this process).
  constexpr int kReaderTimeoutS = 90;
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "CYCLONEDDS_URI=", 15) != 0) env_strings.emplace_back(*e);
  }
  env_strings.push_back("CYCLONEDDS_URI=file://" + config.string());
  std::vector<char*> envp;
  for (std::string& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::string reader_path = GLOCAL_CYCLONE_READER;
  std::string timeout_arg = std::to_string(kReaderTimeoutS);
  std::string linger_arg = "1";  // seconds the reader stays up after its checks, for the audit
  char* argv[] = {reader_path.data(), timeout_arg.data(), linger_arg.data(), nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t reader = 0;
  ASSERT_EQ(posix_spawn(&reader, reader_path.c_str(), &actions, nullptr, argv, envp.data()), 0)
      << "cannot start " << reader_path;
  posix_spawn_file_actions_destroy(&actions);

  int status = 0;
  bool reader_exited = false;
  std::vector<std::string> socket_problems;
  std::vector<std::string> socket_notes;
  int audits = 0;
  size_t max_inet_sockets = 0;
  {
    auto participant = Participant::Create({.name = "ros_interop_publisher"});
    ASSERT_TRUE(participant.ok()) << participant.reason();
    // Latest-value, transient-local writers: the reader gets the last sample even if it matched
    // after the write (the first sample after matching can be lost with VOLATILE).
    const EndpointOptions state{.profile = "glocal_state", .depth = 1, .lockstep = false};
    auto odom = Publisher<nav_msgs::msg::dds_::Odometry_PubSubType>::Create(**participant, INTEROP_TOPIC_ODOMETRY, state);
    auto path = Publisher<nav_msgs::msg::dds_::Path_PubSubType>::Create(**participant, INTEROP_TOPIC_PATH, state);
    auto truth = Publisher<geometry_msgs::msg::dds_::PoseStamped_PubSubType>::Create(**participant, INTEROP_TOPIC_GROUND_TRUTH, state);
    auto cloud = Publisher<sensor_msgs::msg::dds_::PointCloud2_PubSubType>::Create(**participant, INTEROP_TOPIC_POINTS, state);
    ASSERT_TRUE(odom.ok()) << odom.reason();
    ASSERT_TRUE(path.ok()) << path.reason();
    ASSERT_TRUE(truth.ok()) << truth.reason();
    ASSERT_TRUE(cloud.ok()) << cloud.reason();
    const Odometry_ odom_msg = MakeOdometry();
    const Path_ path_msg = MakePath();
    const PoseStamped_ truth_msg = MakeGroundTruth();
    const PointCloud2_ cloud_msg = MakeCloud();

    // Republish until the reader is done: robust against any sample lost around matching.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(kReaderTimeoutS + 30);
    while (std::chrono::steady_clock::now() < deadline) {
      EXPECT_TRUE((*odom)->Write(odom_msg).ok());
      EXPECT_TRUE((*path)->Write(path_msg).ok());
      EXPECT_TRUE((*truth)->Write(truth_msg).ok());
      EXPECT_TRUE((*cloud)->Write(cloud_msg).ok());
      // Cyclone must stay on loopback too.
      const loopback_audit::ProcessSockets sockets = loopback_audit::AuditProcess(reader);
      if (waitpid(reader, &status, WNOHANG) == reader) {
        reader_exited = true;
        break;
      }
      if (sockets.readable) {
        ++audits;
        max_inet_sockets = std::max(max_inet_sockets, sockets.inet.size());
        std::vector<std::string> tolerated;
        for (const std::string& p : loopback_audit::LoopbackViolations(sockets, true, &tolerated)) {
          socket_problems.push_back(p);
        }
        for (const std::string& t : tolerated) {
          if (std::find(socket_notes.begin(), socket_notes.end(), t) == socket_notes.end()) {
            socket_notes.push_back(t);
          }
        }
        for (const loopback_audit::IgmpMembership& m : loopback_audit::ReadIgmp()) {
          if (m.group_hex != loopback_audit::kAllHostsGroupHex) {
            socket_problems.push_back("multicast group " + m.group + " joined on " + m.device);
          }
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    std::cout << "matched Cyclone readers: odometry " << (*odom)->matched_readers() << ", path "
              << (*path)->matched_readers() << ", ground truth " << (*truth)->matched_readers()
              << ", points " << (*cloud)->matched_readers() << std::endl;
    // Endpoints are destroyed here, before their participant.
    odom->reset();
    path->reset();
    truth->reset();
    cloud->reset();
  }
  if (!reader_exited) {
    kill(reader, SIGKILL);
    waitpid(reader, &status, 0);
  }
  const std::string report = ReadFile(log);
  std::cout << "---- Cyclone reader output ----\n" << report << "-------------------------------" << std::endl;
  ASSERT_TRUE(reader_exited) << "the Cyclone reader did not finish";
  ASSERT_TRUE(WIFEXITED(status)) << "the Cyclone reader died, status " << status;
  EXPECT_EQ(WEXITSTATUS(status), 0) << "exit code 2: value mismatch, 3: no sample (no match)";
  EXPECT_NE(report.find(INTEROP_ALL_OK), std::string::npos);
  EXPECT_EQ(report.find("MISMATCH"), std::string::npos);
  EXPECT_EQ(report.find("TIMEOUT"), std::string::npos);
  for (const char* type : {"nav_msgs::msg::dds_::Odometry_", "nav_msgs::msg::dds_::Path_",
                           "geometry_msgs::msg::dds_::PoseStamped_",
                           "sensor_msgs::msg::dds_::PointCloud2_"}) {
    EXPECT_NE(report.find(std::string("as ") + type), std::string::npos) << type;
  }
  std::cout << "Cyclone reader sockets audited " << audits << " time(s), up to " << max_inet_sockets
            << " inet socket(s)" << std::endl;
  EXPECT_GT(max_inet_sockets, 0u) << "the Cyclone reader's sockets were never seen";
  for (const std::string& n : socket_notes) {
    std::cout << "note (Cyclone 0.10 has no option to bind receive sockets to lo): " << n << std::endl;
  }
  for (const std::string& p : socket_problems) ADD_FAILURE() << "Cyclone off loopback: " << p;
}

}  // namespace
}  // namespace glocal::transport
