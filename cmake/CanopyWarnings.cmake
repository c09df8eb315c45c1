# canopy_warnings: the warning set every canopy target builds with.
add_library(canopy_warnings INTERFACE)
target_compile_options(canopy_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor)
if(CANOPY_WERROR)
  target_compile_options(canopy_warnings INTERFACE -Werror)
endif()
add_library(canopy::warnings ALIAS canopy_warnings)
