#pragma once

#include <memory>

#include "glocal/submaps/global_map.h"
#include "glocal/transport/node.h"

namespace glocal::submaps {

// The submaps process: the global map plus what the process around it needs.
struct SubmapsConfig {
  GlobalMapConfig map;
  // Local-area block batches (128 blocks each) sent per step; the rest follows in later steps.
  int32_t max_batches_per_step = 4;
  // Every finished submap and every pose-graph change is written to <run folder>/submaps, and a
  // restarted process resumes from there.
  bool persist = true;
  // A pose-graph solve starts when a submap or a closure arrived and none is running, runs on its
  // own thread while submaps keep coming in, and its result is applied at the first step at least
  // this long (simulated time) after it started: the node waits there if it is not done yet.
  // Applying at a fixed simulated time keeps lockstep runs identical however fast the machine.
  double solve_latency_s = 2.0;

  template <class V>
  void VisitFields(V& v) {
    v("map", map, "the global map");
    v("solve_latency_s", solve_latency_s,
      "a pose-graph solve is applied this long (sim time) after it started");
    v("max_batches_per_step", max_batches_per_step, "local-area block batches per step");
    v("persist", persist, "write submaps and the pose graph to the run folder, resume from it");
  }
  void Validate(ConfigErrors& e) const;
};

// The submaps process's DDS adapter: finished submaps (header + blocks) and loop closures in;
// versioned submap poses and the local area (zero-copy block batches carrying the pose version)
// out. Submaps and the pose graph are persisted as they change; a restarted process reloads them.
Result<std::unique_ptr<transport::Node>> MakeSubmapsNode(const SubmapsConfig& config,
                                                         transport::NodeContext& context);

}  // namespace glocal::submaps
