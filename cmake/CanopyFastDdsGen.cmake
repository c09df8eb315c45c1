# canopy_idl_library(TARGET IDL...): a static library of the C++ types fastddsgen generates from
# the given .idl files at build time (the generated code is never committed). Its include
# directory is PUBLIC and SYSTEM; it is compiled with -w, since generated code is not ours to make
# warning-free, and position-independent, since the DDS code ends up in plugins too.

find_package(fastcdr REQUIRED CONFIG)
find_package(fastrtps 2.9 REQUIRED CONFIG)
find_program(FASTDDSGEN fastddsgen REQUIRED)

function(canopy_idl_library target)
  set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
  set(sources)
  foreach(idl IN LISTS ARGN)
    get_filename_component(stem ${idl} NAME_WE)
    set(outputs ${gen_dir}/${stem}.cxx ${gen_dir}/${stem}PubSubTypes.cxx)
    add_custom_command(
      OUTPUT ${outputs} ${gen_dir}/${stem}.h ${gen_dir}/${stem}PubSubTypes.h
      COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
      COMMAND ${FASTDDSGEN} -replace -d ${gen_dir} ${CMAKE_CURRENT_SOURCE_DIR}/${idl}
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${idl}
      COMMENT "fastddsgen ${idl}"
      VERBATIM)
    list(APPEND sources ${outputs})
  endforeach()
  add_library(${target} STATIC ${sources})
  target_include_directories(${target} SYSTEM PUBLIC ${gen_dir})
  target_link_libraries(${target} PUBLIC fastrtps fastcdr)
  target_compile_options(${target} PRIVATE -w)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
