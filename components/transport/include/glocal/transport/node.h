#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "glocal/common/result.h"
#include "glocal/transport/lockstep.h"
#include "glocal/transport/participant.h"

namespace glocal::transport {

// What a component's DDS node gets from the process that hosts it.
struct NodeContext {
  std::string component;          // also its lockstep member name
  Participant& participant;       // create the node's endpoints on it
  std::filesystem::path run_dir;  // empty: the node writes no files
  uint64_t seed = 1;              // the run's seed; derive per-component streams from it
  // The clock waits for every member's step: work may take what wall time it needs, and
  // nothing may depend on it (the same seed gives the same run).
  bool lockstep = true;
};

// A component's DDS adapter: it creates its endpoints when built, then is driven tick by tick
// by the hosting process (its own, or a thread of the launcher).
class Node {
 public:
  virtual ~Node() = default;
  // One tick: consume the inputs stamped before tick.time, publish outputs stamped tick.time.
  virtual Status Step(const Tick& tick) = 0;
  // The node's entries for the run's summary.json (counters, hashes, queue statistics).
  virtual nlohmann::json Summary() const { return nlohmann::json::object(); }
  // Non-empty after a step: the run should end after this step, for this reason ("collision",
  // "finished"). The clock ends the run once every member has completed the step.
  virtual std::string EndRunRequest() const { return {}; }
  // Called once after the last step (the clock stopped), before Summary(): flush files.
  virtual Status Finish() { return Status::Ok(); }
};

}  // namespace glocal::transport
