#pragma once

// The lockstep barrier (DESIGN.md §4). The clock publishes tick k; every member processes
// the inputs stamped before tick k's time, publishes its outputs stamped with tick k's time,
// waits until those outputs are acknowledged by their readers, and reports StepDone(k). Tick
// k+1 is published only when every member has reported, so no step ever starts on incomplete
// inputs and the outcome does not depend on scheduling: separate processes or threads of one
// process give the same results, bit for bit.
//
// Start-up handshake: every member publishes (transient-local) the matched counts of its
// endpoints; the clock starts only when every member is present and, on every topic, each
// writer has matched all readers and each reader all writers.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "glocal/common/result.h"
#include "glocal/common/time.h"
#include "glocal/transport/participant.h"

namespace glocal::transport {

inline constexpr char kClockTopic[] = "glocal/sim/clock";
inline constexpr char kStepDoneTopic[] = "glocal/sim/step_done";
inline constexpr char kMemberStatusTopic[] = "glocal/sim/member_status";

struct Tick {
  uint64_t step = 0;
  SimTime time;
  SimTime period;
  bool lockstep = true;
};

struct ClockOptions {
  std::vector<std::string> members;  // every member that must report each step
  bool lockstep = true;              // false: realtime, paced by the wall clock
  SimTime step_period = SimTime::FromSeconds(0.1);
  double realtime_factor = 1.0;  // realtime only: sim seconds per wall second
  uint64_t steps = 100;          // ticks 0..steps-1, then stop
  std::chrono::nanoseconds start_timeout = std::chrono::seconds(60);
  std::chrono::nanoseconds step_timeout = std::chrono::seconds(60);
};

struct ClockStats {
  uint64_t steps = 0;
  double start_wall_s = 0.0;  // handshake
  double run_wall_s = 0.0;    // first tick to stop
  uint64_t late_steps =
      0;                   // realtime: ticks at which some member had not finished the previous one
  std::string end_reason;  // "duration", "stopped", "failed", or the reason a member gave
  std::string ended_by;    // the member that ended the run early (empty: none)
  // Every other member left before the owner stopped waiting for them (10 s after the stop
  // tick); false: the owner's writers went away while some member may still have held loans.
  bool members_left = false;
  // Wall time per lockstep step, tick to the last StepDone (percentiles over the run's steps,
  // nearest rank): the spread shows whether the run is limited by every step or by bursts.
  double step_ms_p50 = 0.0, step_ms_p90 = 0.0, step_ms_p99 = 0.0, step_ms_max = 0.0;
};

class LockstepClock {
 public:
  static Result<std::unique_ptr<LockstepClock>> Create(Participant& participant,
                                                       ClockOptions options);
  ~LockstepClock();

  // Handshake, then ticks until `steps` ticks are done or stop is requested; always ends by
  // publishing the stop tick. Fails if a member does not appear or does not finish a step in
  // time, naming the members.
  Status Run(std::stop_token stop);
  ClockStats stats() const { return stats_; }
  // Last completed step (monotonic), readable from other threads for progress display.
  uint64_t current_step() const;

 private:
  struct Impl;
  explicit LockstepClock(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  ClockStats stats_;
};

class LockstepMember {
 public:
  static Result<std::unique_ptr<LockstepMember>> Create(Participant& participant,
                                                        std::string member);
  ~LockstepMember();

  // Announces this member's endpoints until the clock starts, then returns the next tick.
  // nullopt when the run is over (stop tick) or `stop` was requested; an error if the clock
  // publisher disappeared.
  Result<std::optional<Tick>> NextTick(std::stop_token stop);
  // Lockstep ticks: waits until every lockstep writer's samples are acknowledged, then reports
  // StepDone. Realtime ticks: reports at once. A non-empty end_reason asks the clock to end the
  // run after this step (collision, mission finished); every member still completes the step.
  Status FinishStep(const Tick& tick, std::chrono::nanoseconds ack_timeout,
                    const std::string& end_reason = {});

  const std::string& name() const;
  uint64_t ticks_skipped() const;  // realtime: ticks superseded before they were processed

 private:
  struct Impl;
  explicit LockstepMember(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace glocal::transport
