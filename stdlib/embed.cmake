# Writes OUT: a C++ table of the standard-library modules (name -> source).
set(body "")
foreach(path ${MODULES})
  file(RELATIVE_PATH rel ${ROOT} ${path})
  string(REGEX REPLACE "\\.task$" "" name ${rel})
  string(REPLACE "/" "." name ${name})
  file(READ ${path} text)
  string(APPEND body "    {\"${name}\", R\"canopy_module(${text})canopy_module\"},\n")
endforeach()
file(WRITE ${OUT} "// Generated from stdlib/std/*.task by stdlib/embed.cmake. Do not edit.
#include \"canopy/stdlib/modules.h\"

namespace canopy::stdlib {

const std::vector<Module>& modules() {
  static const std::vector<Module> table = {
${body}  };
  return table;
}

const Module* findModule(std::string_view name) {
  for (const Module& m : modules()) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

}  // namespace canopy::stdlib
")
