// Loopback-only check: while a graph of 3 participants in 2 processes is running and matched,
// every UDP/TCP socket our processes own is bound to 127.0.0.1 (and there is no IPv6 or raw
// socket), and no interface has joined a multicast group other than the kernel's all-hosts
// group 224.0.0.1 (in particular not the RTPS default 239.255.0.1).

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "glocal/transport/participant.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/shutdown.h"
#include "glocal/transport/subscriber.h"
#include "glocal_msgs/simPubSubTypes.h"
#include "socket_audit.h"

extern char** environ;

namespace glocal::transport {
namespace {

using StepDonePubSub = glocal_msgs::sim::StepDonePubSubType;
using Audit = loopback_audit::ProcessSockets;

const EndpointOptions kState{.profile = "glocal_state", .depth = 1, .lockstep = false};

SubscriberOptions<StepDonePubSub> StateReader() {
  SubscriberOptions<StepDonePubSub> o;
  o.endpoint = kState;
  return o;
}

// The child: one participant that writes loopback/child and reads loopback/parent, until SIGTERM.
int RunChild() {
  std::stop_source& stop = StopOnSignals();
  const pid_t parent = getppid();
  {
    auto participant = Participant::Create({.name = "loopback_child"});
    if (!participant.ok()) return 2;
    auto pub = Publisher<StepDonePubSub>::Create(**participant, "loopback/child", kState);
    auto sub = Subscriber<StepDonePubSub>::Create(**participant, "loopback/parent", StateReader());
    if (!pub.ok() || !sub.ok()) return 3;
    glocal_msgs::sim::StepDone m;
    m.member("child");
    m.step(1);
    if (!(*pub)->Write(m).ok()) return 4;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(5);
    // Republish: no reliance on the first sample surviving matching.
    while (!stop.stop_requested() && getppid() == parent && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      m.step(m.step() + 1);
      if (!(*pub)->Write(m).ok()) return 4;
    }
    sub->reset();
    pub->reset();
  }
  return 0;
}

TEST(Loopback, EverySocketOnLoopbackAndNoMulticast) {
  // Child first, before this process has any DDS thread.
  std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  std::string flag = "--child";
  char* argv[] = {self.data(), flag.data(), nullptr};
  pid_t child = 0;
  ASSERT_EQ(posix_spawn(&child, self.c_str(), nullptr, nullptr, argv, environ), 0);

  std::vector<Audit> audits;
  std::vector<loopback_audit::IgmpMembership> igmp;
  bool matched = false;
  {
    auto a = Participant::Create({.name = "loopback_parent_a"});
    auto b = Participant::Create({.name = "loopback_parent_b"});
    ASSERT_TRUE(a.ok()) << a.reason();
    ASSERT_TRUE(b.ok()) << b.reason();
    // a -> child, child -> b, a -> b: every participant talks to both others.
    auto a_pub = Publisher<StepDonePubSub>::Create(**a, "loopback/parent", kState);
    auto a_pub_b = Publisher<StepDonePubSub>::Create(**a, "loopback/sibling", kState);
    auto b_sub_child = Subscriber<StepDonePubSub>::Create(**b, "loopback/child", StateReader());
    auto b_sub_a = Subscriber<StepDonePubSub>::Create(**b, "loopback/sibling", StateReader());
    ASSERT_TRUE(a_pub.ok() && a_pub_b.ok() && b_sub_child.ok() && b_sub_a.ok());
    glocal_msgs::sim::StepDone m;
    m.member("parent");
    m.step(1);
    ASSERT_TRUE((*a_pub)->Write(m).ok());
    ASSERT_TRUE((*a_pub_b)->Write(m).ok());

    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(90);
    while (std::chrono::steady_clock::now() < deadline) {
      matched = (*a_pub)->matched_readers() >= 1 && (*a_pub_b)->matched_readers() >= 1 &&
                (*b_sub_child)->matched_writers() >= 1 && (*b_sub_a)->matched_writers() >= 1 &&
                (*b_sub_child)->stats().received >= 1 && (*b_sub_a)->stats().received >= 1;
      if (matched) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      m.step(m.step() + 1);
      ASSERT_TRUE((*a_pub)->Write(m).ok());
      ASSERT_TRUE((*a_pub_b)->Write(m).ok());
    }
    std::cout << "matched: a->child " << (*a_pub)->matched_readers() << ", a->b "
              << (*a_pub_b)->matched_readers() << ", child->b " << (*b_sub_child)->matched_writers()
              << ", b<-a " << (*b_sub_a)->matched_writers() << "; received from child "
              << (*b_sub_child)->stats().received << ", from a " << (*b_sub_a)->stats().received
              << std::endl;
    // Audit while the graph is up (matched or not: a failure to match is reported below).
    audits.push_back(loopback_audit::AuditProcess(getpid()));
    audits.push_back(loopback_audit::AuditProcess(child));
    igmp = loopback_audit::ReadIgmp();

    b_sub_a->reset();
    b_sub_child->reset();
    a_pub_b->reset();
    a_pub->reset();
  }
  kill(child, SIGTERM);
  int status = 0;
  bool exited = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!(exited = waitpid(child, &status, WNOHANG) == child) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!exited) {
    kill(child, SIGKILL);
    waitpid(child, &status, 0);
    CleanShmLeftovers({child});
  }

  EXPECT_TRUE(matched) << "the 3-participant graph did not match within 90 s";
  EXPECT_TRUE(exited && WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status;

  // (a) sockets
  for (const Audit& audit : audits) {
    ASSERT_TRUE(audit.readable) << "cannot read /proc/" << audit.pid << "/fd";
    EXPECT_FALSE(audit.inet.empty()) << "pid " << audit.pid << " has no UDP socket: is DDS running?";
    std::cout << "pid " << audit.pid << ": " << audit.socket_inodes.size() << " socket(s), "
              << audit.inet.size() << " inet:";
    for (const auto& s : audit.inet) std::cout << " " << s.table << ":" << s.local;
    std::cout << std::endl;
    for (const std::string& problem : loopback_audit::LoopbackViolations(audit)) ADD_FAILURE() << problem;
  }
  // (b) multicast memberships on every interface; (c) lo included: only 224.0.0.1 anywhere.
  for (const auto& m : igmp) {
    std::cout << "igmp " << m.device << " " << m.group << std::endl;
    EXPECT_NE(m.group_hex, loopback_audit::kRtpsDefaultGroupHex)
        << "RTPS default multicast group 239.255.0.1 joined on " << m.device;
    EXPECT_EQ(m.group_hex, loopback_audit::kAllHostsGroupHex)
        << "multicast group " << m.group << " joined on " << m.device;
  }
}

}  // namespace
}  // namespace glocal::transport

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "--child") == 0) return glocal::transport::RunChild();
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
