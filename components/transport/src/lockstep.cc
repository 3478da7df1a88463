#include "glocal/transport/lockstep.h"

#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include <unistd.h>

#include <spdlog/spdlog.h>

#include "glocal/transport/convert.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/subscriber.h"
#include "glocal_msgs/simPubSubTypes.h"

namespace glocal::transport {

namespace msg = glocal_msgs::sim;
using Clock = std::chrono::steady_clock;

namespace {

constexpr auto kPollInterval = std::chrono::milliseconds(20);
// A lockstep member re-sends its StepDone when no next tick came this long after it.
constexpr auto kStepDoneResend = std::chrono::milliseconds(500);

EndpointOptions InfraStream() {
  EndpointOptions o;
  o.profile = "glocal_stream";
  o.depth = 256;
  o.lockstep = false;
  return o;
}

EndpointOptions InfraState(int32_t instances = 1) {
  EndpointOptions o;
  o.profile = "glocal_state";
  o.depth = 1;
  o.max_instances = instances;
  o.lockstep = false;
  return o;
}

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string JoinNames(const std::set<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// The endpoints as the handshake sees them: (topic, is_writer, matched).
struct EndpointCount {
  std::string topic;
  bool is_writer;
  int matched;
};

// Empty when, on every topic, each writer has matched every reader and each reader every
// writer; otherwise the first mismatch, for the timeout message.
std::string FindMismatch(const std::vector<std::pair<std::string, EndpointCount>>& endpoints) {
  std::map<std::string, std::pair<int, int>> counts;  // topic -> (writers, readers)
  for (const auto& [owner, e] : endpoints) {
    auto& c = counts[e.topic];
    (e.is_writer ? c.first : c.second) += 1;
  }
  for (const auto& [owner, e] : endpoints) {
    const auto& c = counts[e.topic];
    const int needed = e.is_writer ? c.second : c.first;
    if (e.matched < needed) {
      return owner + "'s " + (e.is_writer ? "writer" : "reader") + " on '" + e.topic +
             "' has matched " + std::to_string(e.matched) + " of " + std::to_string(needed) +
             " peers";
    }
  }
  return {};
}

}  // namespace

// --------------------------------------------------------------------------------------------
struct LockstepClock::Impl {
  Participant& participant;
  ClockOptions options;
  std::unique_ptr<Publisher<msg::ClockPubSubType>> clock;
  std::unique_ptr<Subscriber<msg::StepDonePubSubType>> step_done;
  std::unique_ptr<Subscriber<msg::MemberStatusPubSubType>> status;
  std::map<std::string, msg::MemberStatus> statuses;
  std::atomic<uint64_t> completed{0};
  // Members that asked to end the run, with their reasons (std::map: a fixed order).
  std::map<std::string, std::string> end_requests;

  explicit Impl(Participant& p) : participant(p) {}

  void NoteEndRequest(const msg::StepDone& done) {
    if (done.end_run())
      end_requests.emplace(done.member().to_string(), done.end_reason().to_string());
  }

  Status Publish(uint64_t step, bool stop, const std::string& end_reason = {},
                 const std::string& ended_by = {}) {
    msg::Clock tick;
    tick.step(step);
    tick.time(ToWire(options.step_period * static_cast<int64_t>(step)));
    tick.step_period(ToWire(options.step_period));
    tick.mode(options.lockstep ? msg::MODE_LOCKSTEP : msg::MODE_REALTIME);
    tick.stop(stop);
    tick.end_reason(end_reason);
    tick.ended_by(ended_by);
    return clock->Write(tick);
  }

  void CollectStatuses() {
    for (auto& s : status->TakeAll()) statuses[s->member().to_string()] = *s;
  }

  // Empty when every member is present and all endpoints see each other.
  std::string HandshakeProblem() {
    CollectStatuses();
    std::set<std::string> missing;
    for (const auto& m : options.members) {
      if (!statuses.contains(m) || !statuses[m].ready()) missing.insert(m);
    }
    if (!missing.empty()) return "members not yet announced: " + JoinNames(missing);
    std::vector<std::pair<std::string, EndpointCount>> endpoints;
    endpoints.push_back({"clock", {kClockTopic, true, clock->matched_readers()}});
    endpoints.push_back({"clock", {kStepDoneTopic, false, step_done->matched_writers()}});
    for (const auto& m : options.members) {
      for (const auto& e : statuses[m].endpoints()) {
        endpoints.push_back({m, {e.topic().to_string(), e.is_writer(), e.matched()}});
      }
    }
    return FindMismatch(endpoints);
  }

  Status Handshake(std::stop_token stop) {
    const auto deadline = Clock::now() + options.start_timeout;
    std::string problem;
    while (!stop.stop_requested()) {
      problem = HandshakeProblem();
      if (problem.empty()) return Status::Ok();
      if (Clock::now() > deadline) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (stop.stop_requested()) return Error{"stopped during the start-up handshake"};
    return Error{"lockstep start-up timed out after " +
                 std::to_string(std::chrono::duration<double>(options.start_timeout).count()) +
                 " s: " + problem};
  }

  // Realtime: whether every member has reported `step` (or later), without waiting.
  std::map<std::string, uint64_t> last_done;
  bool AllDone(uint64_t step) {
    while (auto done = step_done->WaitTake(std::chrono::nanoseconds(0))) {
      uint64_t& last = last_done[done->member().to_string()];
      last = std::max(last, done->step() + 1);
      NoteEndRequest(*done);
    }
    return std::all_of(options.members.begin(), options.members.end(),
                       [&](const std::string& m) { return last_done[m] > step; });
  }

  // Waits for StepDone(step) from every member.
  Status AwaitStep(uint64_t step, std::stop_token stop) {
    std::set<std::string> pending(options.members.begin(), options.members.end());
    const auto deadline = Clock::now() + options.step_timeout;
    while (!pending.empty()) {
      if (stop.stop_requested()) return Error{"stopped"};
      if (Clock::now() > deadline) {
        return Error{"step " + std::to_string(step) + " not finished within " +
                     std::to_string(std::chrono::duration<double>(options.step_timeout).count()) +
                     " s by: " + JoinNames(pending)};
      }
      auto done = step_done->WaitTake(kPollInterval);
      if (done && done->step() == step) {
        pending.erase(done->member().to_string());
        NoteEndRequest(*done);
      }
    }
    return Status::Ok();
  }
};

LockstepClock::LockstepClock(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LockstepClock::~LockstepClock() = default;

Result<std::unique_ptr<LockstepClock>> LockstepClock::Create(Participant& participant,
                                                             ClockOptions options) {
  if (options.members.empty()) return Error{"lockstep clock needs at least one member"};
  if (options.step_period <= SimTime::Zero()) return Error{"lockstep step period must be > 0"};
  auto impl = std::make_unique<Impl>(participant);
  impl->options = std::move(options);
  auto clock = Publisher<msg::ClockPubSubType>::Create(participant, kClockTopic, InfraState());
  if (!clock.ok()) return Error{clock.reason()};
  impl->clock = std::move(clock).value();
  SubscriberOptions<msg::StepDonePubSubType> done_options;
  done_options.endpoint = InfraStream();
  done_options.queue_capacity = 1024;
  auto done =
      Subscriber<msg::StepDonePubSubType>::Create(participant, kStepDoneTopic, done_options);
  if (!done.ok()) return Error{done.reason()};
  impl->step_done = std::move(done).value();
  SubscriberOptions<msg::MemberStatusPubSubType> status_options;
  status_options.endpoint = InfraState(64);
  status_options.queue_capacity = 256;
  auto status = Subscriber<msg::MemberStatusPubSubType>::Create(participant, kMemberStatusTopic,
                                                                status_options);
  if (!status.ok()) return Error{status.reason()};
  impl->status = std::move(status).value();
  return std::unique_ptr<LockstepClock>(new LockstepClock(std::move(impl)));
}

uint64_t LockstepClock::current_step() const { return impl_->completed.load(); }

Status LockstepClock::Run(std::stop_token stop) {
  Impl& d = *impl_;
  const auto start = Clock::now();
  Status result = d.Handshake(stop);
  stats_.start_wall_s = SecondsSince(start);
  const auto run_start = Clock::now();
  if (result.ok()) {
    spdlog::info("lockstep: {} members ready after {:.3f} s; {} ticks of {} ({})",
                 d.options.members.size(), stats_.start_wall_s, d.options.steps,
                 d.options.step_period.ToString(), d.options.lockstep ? "lockstep" : "realtime");
    // A member's request to end the run takes effect after one more step, so that what every
    // member published in the requesting step (a final status, the collision) is consumed.
    std::optional<uint64_t> final_step;
    std::map<std::string, std::string> requests;
    std::vector<double> step_ms;
    for (uint64_t step = 0; step < d.options.steps && !stop.stop_requested(); ++step) {
      const auto step_start = Clock::now();
      if (!d.options.lockstep) {
        const auto due =
            run_start + std::chrono::duration_cast<Clock::duration>(
                            d.options.step_period.ToDuration() * step / d.options.realtime_factor);
        std::this_thread::sleep_until(due);
      }
      if (Status s = d.Publish(step, false); !s.ok()) {
        result = s;
        break;
      }
      if (d.options.lockstep) {
        if (Status s = d.AwaitStep(step, stop); !s.ok()) {
          if (!stop.stop_requested()) result = s;
          break;
        }
      } else if (step > 0 && !d.AllDone(step - 1)) {
        ++stats_.late_steps;  // realtime: some member was still busy with the previous tick
      }
      d.completed.store(step + 1);
      ++stats_.steps;
      if (d.options.lockstep) step_ms.push_back(SecondsSince(step_start) * 1e3);
      if (!final_step && !d.end_requests.empty()) {
        final_step = step + 1;
        requests = d.end_requests;
      }
      if (final_step && step >= *final_step) break;
    }
    if (!step_ms.empty()) {
      std::sort(step_ms.begin(), step_ms.end());
      const auto rank = [&](double q) {
        return step_ms[std::min(step_ms.size() - 1, static_cast<size_t>(q * step_ms.size()))];
      };
      stats_.step_ms_p50 = rank(0.5);
      stats_.step_ms_p90 = rank(0.9);
      stats_.step_ms_p99 = rank(0.99);
      stats_.step_ms_max = step_ms.back();
    }
    // The first member in name order decides the reason when several ask in the same step.
    if (!requests.empty()) {
      stats_.ended_by = requests.begin()->first;
      stats_.end_reason = requests.begin()->second;
    }
  }
  if (stats_.end_reason.empty()) {
    stats_.end_reason = stop.stop_requested() ? "stopped" : result.ok() ? "duration" : "failed";
  }
  stats_.run_wall_s = SecondsSince(run_start);
  // Always publish the stop tick so members leave their loops; keep it until they have it.
  const uint64_t last = d.completed.load();
  if (Status s = d.Publish(last, true, stats_.end_reason, stats_.ended_by);
      !s.ok() && result.ok()) {
    result = s;
  }
  (void)d.clock->WaitForAcknowledgments(std::chrono::seconds(2));
  // Keep this process's writers alive until every other member has left (its StepDone writer,
  // deleted after its node and clock reader, is gone): a member returns the zero-copy loans it
  // still holds while leaving, and Fast DDS 2.9 crashes in return_loan when the sample's writer
  // has already been deleted. The owner's own member is the one writer that stays. Not the
  // clock's readers: a non-member (the launcher's progress display, a tool) may read the clock
  // until after the owner has finished, which held every run here for the full 10 s.
  const auto leave_deadline = Clock::now() + std::chrono::seconds(10);
  for (;;) {
    stats_.members_left = d.step_done->matched_writers() <= 1;
    if (stats_.members_left || Clock::now() >= leave_deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return result;
}

// --------------------------------------------------------------------------------------------
struct LockstepMember::Impl {
  Participant& participant;
  std::string name;
  // Declared first, so deleted last: the clock takes this writer's disappearance as the
  // member's leaving (LockstepClock::Run), after its clock reader is gone.
  std::unique_ptr<Publisher<msg::StepDonePubSubType>> step_done;
  std::unique_ptr<Subscriber<msg::ClockPubSubType>> clock;
  std::unique_ptr<Publisher<msg::MemberStatusPubSubType>> status;
  bool started = false;
  bool clock_seen = false;
  uint64_t announced_changes = ~uint64_t{0};
  uint64_t skipped = 0;
  // The last lockstep StepDone, re-sent while no next tick comes: a member that (re)joined a
  // running clock can write its first StepDone before the clock's reader has matched its writer
  // (the writer side may match first), and a volatile reader drops what was written before it
  // matched, so the clock would wait for that step forever. The clock takes duplicates as one.
  std::optional<msg::StepDone> unconfirmed_done;
  Clock::time_point done_sent;

  explicit Impl(Participant& p) : participant(p) {}

  Status Announce() {
    msg::MemberStatus s;
    s.member(name);
    s.pid(static_cast<int32_t>(::getpid()));
    s.ready(true);
    s.endpoints().push_back(StatusOf(kClockTopic, false, clock->matched_writers()));
    s.endpoints().push_back(StatusOf(kStepDoneTopic, true, step_done->matched_readers()));
    for (const EndpointInfo& e : participant.Endpoints()) {
      if (!e.lockstep) continue;
      if (s.endpoints().size() >= 64)
        return Error{"member " + name + " has more than 64 endpoints"};
      s.endpoints().push_back(StatusOf(e.topic, e.is_writer, e.matched()));
    }
    return status->Write(s);
  }

  static msg::EndpointStatus StatusOf(const std::string& topic, bool is_writer, int matched) {
    msg::EndpointStatus e;
    e.topic(topic);
    e.is_writer(is_writer);
    e.matched(matched);
    return e;
  }
};

LockstepMember::LockstepMember(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LockstepMember::~LockstepMember() = default;

Result<std::unique_ptr<LockstepMember>> LockstepMember::Create(Participant& participant,
                                                               std::string member) {
  if (member.empty() || member.size() > 64) {
    return Error{"lockstep member name '" + member + "' must have 1..64 characters"};
  }
  for (const EndpointInfo& e : participant.Endpoints()) {
    if (e.topic.size() > 128) return Error{"topic name '" + e.topic + "' exceeds 128 characters"};
  }
  auto impl = std::make_unique<Impl>(participant);
  impl->name = std::move(member);
  SubscriberOptions<msg::ClockPubSubType> clock_options;
  clock_options.endpoint = InfraState();
  clock_options.queue_capacity = 1024;
  auto clock = Subscriber<msg::ClockPubSubType>::Create(participant, kClockTopic, clock_options);
  if (!clock.ok()) return Error{clock.reason()};
  impl->clock = std::move(clock).value();
  auto done =
      Publisher<msg::StepDonePubSubType>::Create(participant, kStepDoneTopic, InfraStream());
  if (!done.ok()) return Error{done.reason()};
  impl->step_done = std::move(done).value();
  auto status = Publisher<msg::MemberStatusPubSubType>::Create(participant, kMemberStatusTopic,
                                                               InfraState(1));
  if (!status.ok()) return Error{status.reason()};
  impl->status = std::move(status).value();
  return std::unique_ptr<LockstepMember>(new LockstepMember(std::move(impl)));
}

const std::string& LockstepMember::name() const { return impl_->name; }
uint64_t LockstepMember::ticks_skipped() const { return impl_->skipped; }

Result<std::optional<Tick>> LockstepMember::NextTick(std::stop_token stop) {
  Impl& d = *impl_;
  while (!stop.stop_requested()) {
    if (!d.started) {
      // Until the first tick, keep the clock informed about our endpoints' matches.
      const uint64_t changes = d.participant.change_count();
      if (changes != d.announced_changes) {
        if (Status s = d.Announce(); !s.ok()) return Error{s.reason()};
        d.announced_changes = changes;
      }
    }
    std::vector<std::unique_ptr<msg::Clock>> ticks;
    if (auto first = d.clock->WaitTake(kPollInterval)) {
      ticks.push_back(std::move(first));
      for (auto& more : d.clock->TakeAll()) ticks.push_back(std::move(more));
    }
    if (d.clock->matched_writers() > 0) d.clock_seen = true;
    if (ticks.empty()) {
      if (d.clock_seen && d.clock->matched_writers() == 0) {
        return Error{"member " + d.name + ": the clock publisher disappeared"};
      }
      if (d.unconfirmed_done && Clock::now() - d.done_sent > kStepDoneResend) {
        if (Status s = d.step_done->Write(*d.unconfirmed_done); !s.ok()) return Error{s.reason()};
        d.done_sent = Clock::now();
      }
      continue;
    }
    d.unconfirmed_done.reset();
    // Realtime ticks can queue up behind a slow step: run the newest, count the rest.
    d.skipped += ticks.size() - 1;
    const msg::Clock& t = *ticks.back();
    if (t.stop()) return std::optional<Tick>{};
    d.started = true;
    return std::optional<Tick>(Tick{.step = t.step(),
                                    .time = FromWire(t.time()),
                                    .period = FromWire(t.step_period()),
                                    .lockstep = t.mode() == msg::MODE_LOCKSTEP});
  }
  return std::optional<Tick>{};
}

Status LockstepMember::FinishStep(const Tick& tick, std::chrono::nanoseconds ack_timeout,
                                  const std::string& end_reason) {
  Impl& d = *impl_;
  if (tick.lockstep) {
    if (Status s = d.participant.WaitForAllAcknowledgments(ack_timeout); !s.ok()) {
      return Error{"member " + d.name + " step " + std::to_string(tick.step) + ": " + s.reason()};
    }
  }
  msg::StepDone done;
  done.member(d.name);
  done.step(tick.step);
  done.end_run(!end_reason.empty());
  done.end_reason(end_reason.substr(0, 255));
  if (Status s = d.step_done->Write(done); !s.ok()) return s;
  if (tick.lockstep) {
    d.unconfirmed_done = done;
    d.done_sent = Clock::now();
  }
  return Status::Ok();
}

}  // namespace glocal::transport
