// Transport wrappers in one process: bounded queues, stamps, validation, loans, lockstep.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include "glocal/transport/convert.h"
#include "glocal/transport/lockstep.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/subscriber.h"
#include "glocal_msgs/evaluationPubSubTypes.h"
#include "glocal_msgs/mappingPubSubTypes.h"
#include "glocal_msgs/simPubSubTypes.h"

namespace glocal::transport {
namespace {

using namespace std::chrono_literals;
using ProgressType = glocal_msgs::evaluation::ProgressPubSubType;
using Progress = glocal_msgs::evaluation::Progress;

Progress MakeProgress(int64_t stamp_ns, double coverage) {
  Progress p;
  p.header().stamp().nanoseconds(stamp_ns);
  p.coverage(coverage);
  return p;
}

std::unique_ptr<Participant> MakeParticipant(const std::string& name) {
  auto p = Participant::Create({.name = name});
  EXPECT_TRUE(p.ok()) << p.reason();
  return std::move(p).value();
}

template <class Pub, class Sub>
void WaitMatched(Pub& pub, Sub& sub) {
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while ((pub.matched_readers() < 1 || sub.matched_writers() < 1) &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_GE(pub.matched_readers(), 1);
  ASSERT_GE(sub.matched_writers(), 1);
}

TEST(ReaderQueue, TakeBeforeOrdersByStampThenSequenceAndKeepsLaterOnes) {
  detail::ReaderQueue<int> queue(16);
  std::vector<detail::ReaderQueue<int>::Entry> incoming = {
      {SimTime::FromNanoseconds(20), 1, 1}, {SimTime::FromNanoseconds(10), 3, 2},
      {SimTime::FromNanoseconds(10), 2, 3}, {SimTime::FromNanoseconds(30), 4, 4}};
  queue.set_take([&](auto& out) {
    for (auto& e : incoming) out.push_back(std::move(e));
    incoming.clear();
  }, "test");
  EXPECT_EQ(queue.TakeBefore(SimTime::FromNanoseconds(30)), (std::vector<int>{3, 2, 1}));
  EXPECT_EQ(queue.TakeAll(), (std::vector<int>{4}));
  EXPECT_EQ(queue.stats().received, 4u);
}

TEST(ReaderQueue, OverflowDropsOldestAndCounts) {
  detail::ReaderQueue<int> queue(2);
  int next = 0;
  queue.set_take([&](auto& out) {
    for (; next < 5; ++next) out.push_back({SimTime::Zero(), next, next});
  }, "test", /*warn_on_overflow=*/false);
  queue.OnData();
  EXPECT_EQ(queue.TakeAll(), (std::vector<int>{3, 4}));
  EXPECT_EQ(queue.stats().dropped_overflow, 3u);
}

TEST(Convert, TimesAndPosesRoundTrip) {
  const SimTime t = SimTime::FromNanoseconds(-1'500'000'001);
  EXPECT_EQ(FromWire(ToWire(t)), t);
  const auto ros = ToRosTime(t);
  EXPECT_EQ(ros.sec(), -2);
  EXPECT_EQ(ros.nanosec(), 499'999'999u);
  EXPECT_EQ(FromWire(ros), t);
  const Transform pose = MakeTransform(Vector3(1, -2, 3), Quaternion(Eigen::AngleAxisd(0.7, Vector3(1, 2, 3).normalized())));
  EXPECT_TRUE(FromWire(ToWire(pose)).isApprox(pose, 1e-12));
  EXPECT_TRUE(FromWire(ToRosPose(pose)).isApprox(pose, 1e-12));
  const Pose4Dof p(Vector3(4, 5, 6), 3.0);
  EXPECT_TRUE(FromWire(ToWire(p)).IsApprox(p));
}

TEST(Participant, RejectsUnknownProfileAndMismatchedTopicType) {
  auto bad = Participant::Create({.name = "bad", .profile = "no_such_profile"});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.reason().find("no_such_profile"), std::string::npos);

  auto participant = MakeParticipant("types");
  auto a = Publisher<ProgressType>::Create(*participant, "unit/same_topic");
  ASSERT_TRUE(a.ok()) << a.reason();
  auto b = Publisher<glocal_msgs::sim::ClockPubSubType>::Create(*participant, "unit/same_topic");
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.reason().find("already has type"), std::string::npos) << b.reason();
  a->reset();
}

TEST(PubSub, TakeBeforeDeliversOnlyEarlierStampsInOrder) {
  auto participant = MakeParticipant("pubsub");
  auto pub = Publisher<ProgressType>::Create(*participant, "unit/progress");
  auto sub = Subscriber<ProgressType>::Create(*participant, "unit/progress");
  ASSERT_TRUE(pub.ok() && sub.ok());
  WaitMatched(**pub, **sub);
  for (int64_t stamp : {300, 100, 200, 400}) {
    ASSERT_TRUE((*pub)->Write(MakeProgress(stamp, 0.01 * static_cast<double>(stamp))).ok());
  }
  ASSERT_TRUE((*pub)->WaitForAcknowledgments(10s).ok());
  auto early = (*sub)->TakeBefore(SimTime::FromNanoseconds(301));
  ASSERT_EQ(early.size(), 3u);
  EXPECT_EQ(early[0]->header().stamp().nanoseconds(), 100);
  EXPECT_EQ(early[1]->header().stamp().nanoseconds(), 200);
  EXPECT_EQ(early[2]->header().stamp().nanoseconds(), 300);
  auto rest = (*sub)->TakeAll();
  ASSERT_EQ(rest.size(), 1u);
  EXPECT_EQ(rest[0]->header().stamp().nanoseconds(), 400);
  EXPECT_EQ((*sub)->stats().received, 4u);
  sub->reset();
  pub->reset();
}

TEST(PubSub, InvalidMessagesAreDroppedAndCounted) {
  auto participant = MakeParticipant("validate");
  auto pub = Publisher<ProgressType>::Create(*participant, "unit/validated");
  SubscriberOptions<ProgressType> options;
  options.validate = [](const Progress& p) -> Status {
    if (!(p.coverage() >= 0.0 && p.coverage() <= 1.0)) return Error{"coverage outside [0, 1]"};
    return Status::Ok();
  };
  auto sub = Subscriber<ProgressType>::Create(*participant, "unit/validated", options);
  ASSERT_TRUE(pub.ok() && sub.ok());
  WaitMatched(**pub, **sub);
  ASSERT_TRUE((*pub)->Write(MakeProgress(1, 0.5)).ok());
  ASSERT_TRUE((*pub)->Write(MakeProgress(2, std::nan(""))).ok());
  ASSERT_TRUE((*pub)->Write(MakeProgress(3, 7.0)).ok());
  ASSERT_TRUE((*pub)->WaitForAcknowledgments(10s).ok());
  auto good = (*sub)->TakeAll();
  ASSERT_EQ(good.size(), 1u);
  EXPECT_EQ(good[0]->coverage(), 0.5);
  EXPECT_EQ((*sub)->stats().dropped_invalid, 2u);
  sub->reset();
  pub->reset();
}

TEST(PubSub, LoanedBlockBatchArrivesAndUnwrittenLoanIsReturned) {
  using BatchType = glocal_msgs::mapping::TsdfBlockBatchPubSubType;
  auto participant = MakeParticipant("loans");
  EndpointOptions endpoint;
  endpoint.depth = 4;
  auto pub = Publisher<BatchType>::Create(*participant, "unit/blocks", endpoint);
  auto sub = LoanSubscriber<BatchType>::Create(*participant, "unit/blocks", endpoint, 2);
  ASSERT_TRUE(pub.ok()) << pub.reason();
  ASSERT_TRUE(sub.ok()) << sub.reason();
  WaitMatched(**pub, **sub);
  {
    // Borrowed and dropped without writing: must go back to the pool, not leak a slot.
    for (int i = 0; i < 10; ++i) ASSERT_TRUE((*pub)->Borrow().ok());
  }
  auto loan = (*pub)->Borrow();
  ASSERT_TRUE(loan.ok()) << loan.reason();
  (*loan)->num_blocks(3);
  (*loan)->distance()[4095] = 1.25f;
  ASSERT_TRUE((*pub)->Write(std::move(*loan)).ok());
  auto sample = (*sub)->WaitTake(10s);
  ASSERT_TRUE(sample.has_value());
  EXPECT_EQ((*sample)->num_blocks(), 3u);
  EXPECT_EQ((*sample)->distance()[4095], 1.25f);
  EXPECT_TRUE(sample->valid());
  sample.reset();
  sub->reset();
  pub->reset();
}

// A clock and two members, each with its own participant, as threads.
TEST(Lockstep, MembersSeeEveryTickInOrderThenStop) {
  auto clock_participant = MakeParticipant("clock");
  ClockOptions options;
  options.members = {"a", "b"};
  options.steps = 25;
  options.start_timeout = 30s;
  options.step_timeout = 30s;
  auto clock = LockstepClock::Create(*clock_participant, options);
  ASSERT_TRUE(clock.ok()) << clock.reason();
  std::vector<std::vector<uint64_t>> seen(2);
  std::vector<std::thread> members;
  for (int i = 0; i < 2; ++i) {
    members.emplace_back([&, i] {
      auto participant = MakeParticipant(i == 0 ? "member_a" : "member_b");
      auto member = LockstepMember::Create(*participant, i == 0 ? "a" : "b");
      ASSERT_TRUE(member.ok()) << member.reason();
      for (;;) {
        auto tick = (*member)->NextTick({});
        ASSERT_TRUE(tick.ok()) << tick.reason();
        if (!tick->has_value()) break;
        seen[i].push_back((*tick)->step);
        EXPECT_EQ((*tick)->time, SimTime::FromSeconds(0.1) * static_cast<int64_t>((*tick)->step));
        ASSERT_TRUE((*member)->FinishStep(**tick, 10s).ok());
      }
      member->reset();
    });
  }
  Status run = (*clock)->Run({});
  for (auto& m : members) m.join();
  EXPECT_TRUE(run.ok()) << run.reason();
  std::vector<uint64_t> expected(25);
  for (uint64_t k = 0; k < 25; ++k) expected[k] = k;
  EXPECT_EQ(seen[0], expected);
  EXPECT_EQ(seen[1], expected);
  EXPECT_EQ((*clock)->stats().steps, 25u);
  clock->reset();
}

TEST(Lockstep, StartTimeoutNamesTheMissingMember) {
  auto participant = MakeParticipant("lonely_clock");
  ClockOptions options;
  options.members = {"ghost"};
  options.start_timeout = 1s;
  auto clock = LockstepClock::Create(*participant, options);
  ASSERT_TRUE(clock.ok());
  Status run = (*clock)->Run({});
  ASSERT_FALSE(run.ok());
  EXPECT_NE(run.reason().find("ghost"), std::string::npos) << run.reason();
  clock->reset();
}

}  // namespace
}  // namespace glocal::transport
