#pragma once

// Configuration of the planning component: `explore` is the exploration planner (local
// planning, global paths from the frontier service, the state machine); `route` the stand-in
// that flies a fixed route.

#include <string>

#include "glocal/common/config.h"
#include "glocal/planning/explorer.h"
#include "glocal/planning/route_planner.h"

namespace glocal::planning {

struct PlanningConfig {
  std::string planner = "route";
  bool end_run_when_done = true;  // route flown (or exploration finished): end the run
  // Explore: every step's pose, target, window distances and decision to planning_trace.csv
  // in the run folder (about 150 bytes a step), for replaying what the planner knew.
  bool trace = false;
  RouteConfig route;
  ExplorerConfig explore;

  template <class V>
  void VisitFields(V& v) {
    v("planner", planner, "explore (the exploration planner) or route (fly a fixed route)");
    v("end_run_when_done", end_run_when_done,
      "end the run when the planner is done (route flown, or exploration finished)");
    v("trace", trace,
      "planner: explore; write each step's pose, target, window distances and decision to "
      "planning_trace.csv in the run folder");
    v("route", route, "planner: route");
    v("explore", explore, "planner: explore");
  }
  void Validate(ConfigErrors& e) const { e.CheckOneOf("planner", planner, {"explore", "route"}); }
};

}  // namespace glocal::planning
