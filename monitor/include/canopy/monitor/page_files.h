#pragma once

/// The monitor's page (monitor/web/), embedded in the binary at build time by
/// monitor/embed.cmake: index.html at "/", the script and the style sheet by their names.

#include <vector>

#include "canopy/monitor/web_server.h"

namespace canopy::monitor {

std::vector<StaticFile> pageFiles();

}  // namespace canopy::monitor
