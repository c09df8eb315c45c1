#include "canopy/engine/host_context.h"

#include <utility>

namespace canopy::engine {

namespace {
HostContext& storage() {
  static HostContext context;
  return context;
}
}  // namespace

const HostContext& hostContext() {
  return storage();
}

void setHostContext(HostContext context) {
  storage() = std::move(context);
}

}  // namespace canopy::engine
