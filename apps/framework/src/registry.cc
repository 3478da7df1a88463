#include "glocal/app/component.h"
#include "glocal/evaluation/node/evaluation_node.h"
#include "glocal/frontiers/node/frontiers_node.h"
#include "glocal/planning/node/planning_node.h"
#include "glocal/relay/node/relay_nodes.h"
#include "glocal/sensing/node/sensing_node.h"
#include "glocal/sliding_window/node/sliding_window_node.h"
#include "glocal/submaps/node/submaps_node.h"

namespace glocal::app {

const std::vector<ComponentSpec>& Components() {
  static const std::vector<ComponentSpec> kComponents = {
      DefineComponent<sensing::SensingConfig>("sensing", &sensing::MakeSensingNode),
      DefineComponent<sliding_window::SlidingWindowConfig>("sliding_window",
                                                           &sliding_window::MakeSlidingWindowNode),
      DefineComponent<submaps::SubmapsConfig>("submaps", &submaps::MakeSubmapsNode),
      DefineComponent<frontiers::FrontiersConfig>("frontiers", &frontiers::MakeFrontiersNode),
      DefineComponent<planning::PlanningConfig>("planning", &planning::MakePlanningNode),
      DefineComponent<evaluation::EvaluationConfig>("evaluation", &evaluation::MakeEvaluationNode),
      DefineComponent<relay::SourceConfig>("relay_source", &relay::MakeSourceNode),
      DefineComponent<relay::StageConfig>("relay_stage", &relay::MakeStageNode),
      DefineComponent<relay::SinkConfig>("relay_sink", &relay::MakeSinkNode),
  };
  return kComponents;
}

}  // namespace glocal::app
