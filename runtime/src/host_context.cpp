#include "canopy/runtime/host_context.h"

#include <utility>

namespace canopy::runtime {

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

}  // namespace canopy::runtime
