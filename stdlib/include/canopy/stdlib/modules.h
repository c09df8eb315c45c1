#pragma once
/// The standard library's .task modules, embedded in the binary.

#include <string_view>
#include <vector>

namespace canopy::stdlib {

struct Module {
  std::string_view name;    ///< `std.nav`
  std::string_view source;  ///< the module's .task text
};

const std::vector<Module>& modules();
const Module* findModule(std::string_view name);

}  // namespace canopy::stdlib
