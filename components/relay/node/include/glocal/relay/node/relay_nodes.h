#pragma once

#include <memory>

#include "glocal/relay/relay.h"
#include "glocal/transport/node.h"

namespace glocal::relay {

inline constexpr char kSourceTopic[] = "glocal/relay/source";
inline constexpr char kStageTopic[] = "glocal/relay/stage";

Result<std::unique_ptr<transport::Node>> MakeSourceNode(const SourceConfig& config,
                                                        transport::NodeContext& context);
Result<std::unique_ptr<transport::Node>> MakeStageNode(const StageConfig& config,
                                                       transport::NodeContext& context);
Result<std::unique_ptr<transport::Node>> MakeSinkNode(const SinkConfig& config,
                                                      transport::NodeContext& context);

}  // namespace glocal::relay
