#pragma once

#include <memory>

#include "glocal/evaluation/evaluator.h"
#include "glocal/transport/node.h"

namespace glocal::evaluation {

// The evaluator process's DDS adapter: ground truth, scans, collisions and the planner's
// status in; progress out; the run record written into the run folder.
Result<std::unique_ptr<transport::Node>> MakeEvaluationNode(const EvaluationConfig& config,
                                                            transport::NodeContext& context);

}  // namespace glocal::evaluation
