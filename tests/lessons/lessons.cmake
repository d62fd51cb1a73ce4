# Every lesson of lessons/ is a test (label `lessons`): `radiosity lesson` runs it headless and
# exits 1 when its claim does not hold. Serial, so that the lessons that time the kernels
# measure them on an unloaded machine.
file(GLOB RAD_LESSON_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lessons/[0-9][0-9]_*)
foreach(dir ${RAD_LESSON_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/lesson.json)
    get_filename_component(slug ${dir} NAME)
    add_test(NAME lesson.${slug}
      COMMAND $<TARGET_FILE:radiosity> lesson ${dir} --out ${CMAKE_BINARY_DIR}/lesson-out/${slug} --quiet)
    set_tests_properties(lesson.${slug} PROPERTIES LABELS lessons RUN_SERIAL TRUE TIMEOUT 300)
  endif()
endforeach()
