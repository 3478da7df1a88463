#pragma once

// Configuration of the planning component. `route` is the stand-in that flies a fixed route;
// the exploration planner joins it as another choice.

#include <string>

#include "glocal/common/config.h"
#include "glocal/planning/route_planner.h"

namespace glocal::planning {

struct PlanningConfig {
  std::string planner = "route";
  bool end_run_when_done = true;  // route flown (or exploration finished): end the run
  RouteConfig route;

  template <class V>
  void VisitFields(V& v) {
    v("planner", planner, "route (fly a fixed route)");
    v("end_run_when_done", end_run_when_done, "end the run when the planner is done");
    v("route", route, "planner: route");
  }
  void Validate(ConfigErrors& e) const { e.CheckOneOf("planner", planner, {"route"}); }
};

}  // namespace glocal::planning
