#include "glocal/app/component.h"
#include "glocal/relay/node/relay_nodes.h"

namespace glocal::app {

const std::vector<ComponentSpec>& Components() {
  static const std::vector<ComponentSpec> kComponents = {
      DefineComponent<relay::SourceConfig>("relay_source", &relay::MakeSourceNode),
      DefineComponent<relay::StageConfig>("relay_stage", &relay::MakeStageNode),
      DefineComponent<relay::SinkConfig>("relay_sink", &relay::MakeSinkNode),
  };
  return kComponents;
}

}  // namespace glocal::app
