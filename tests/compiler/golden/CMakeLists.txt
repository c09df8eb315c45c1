# Golden tests: every tests/compiler/golden/STAGE/NAME.task is a test named
# golden/STAGE/NAME, checked by golden.sh against the files beside it.
# Regenerate with CANOPY_UPDATE_GOLDEN=1 (see golden.sh).
file(GLOB stage_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(stage_dir ${stage_dirs})
  if(NOT IS_DIRECTORY ${stage_dir})
    continue()
  endif()
  get_filename_component(stage ${stage_dir} NAME)
  file(GLOB inputs CONFIGURE_DEPENDS ${stage_dir}/*.task)
  foreach(input ${inputs})
    get_filename_component(name ${input} NAME_WE)
    add_test(NAME golden/${stage}/${name}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/golden.sh $<TARGET_FILE:canopy> ${stage} ${stage_dir} ${name})
    set_tests_properties(golden/${stage}/${name} PROPERTIES LABELS "golden" TIMEOUT 30)
  endforeach()
endforeach()
