# Writes OUT: the page's files (FILES, under ROOT) as a C++ table, so the page is served from the
# binary itself, offline and without a build step of its own.
set(body "")
foreach(path ${FILES})
  file(RELATIVE_PATH rel ${ROOT} ${path})
  if(rel STREQUAL "index.html")
    set(url "/")
  else()
    set(url "/${rel}")
  endif()
  if(rel MATCHES "\\.html$")
    set(type "text/html; charset=utf-8")
  elseif(rel MATCHES "\\.js$")
    set(type "text/javascript; charset=utf-8")
  elseif(rel MATCHES "\\.css$")
    set(type "text/css; charset=utf-8")
  else()
    set(type "application/octet-stream")
  endif()
  file(READ ${path} text)
  string(APPEND body "      {\"${url}\", \"${type}\", R\"canopy_page(${text})canopy_page\"},\n")
endforeach()
file(WRITE ${OUT} "// Generated from monitor/web/ by monitor/embed.cmake. Do not edit.
#include \"canopy/monitor/page_files.h\"

namespace canopy::monitor {

std::vector<StaticFile> pageFiles() {
  return {
${body}  };
}

}  // namespace canopy::monitor
")
