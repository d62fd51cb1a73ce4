# The students' plug-ins end to end (issue 15): new-kernel -> build the starter against this
# build folder -> `check` fails it naming the furnace -> fill in the lines -> `check` passes;
# the mesher and display starters as written; a plug-in of another interface version, one
# without RAD_PLUGIN() and one that registers an existing name are refused. Included from
# tests/CMakeLists.txt.
add_test(NAME plugins.end_to_end
  COMMAND ${CMAKE_CURRENT_LIST_DIR}/end_to_end.sh $<TARGET_FILE:radiosity> ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/plugins_end_to_end ${CMAKE_CURRENT_LIST_DIR} ${CMAKE_COMMAND})
set_tests_properties(plugins.end_to_end PROPERTIES LABELS plugins TIMEOUT 300)
# The exercises of lessons/exercises/: each starter fails its check, the reference lines pass it.
add_test(NAME plugins.exercises
  COMMAND ${CMAKE_CURRENT_LIST_DIR}/exercises.sh $<TARGET_FILE:radiosity> ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/plugins_exercises ${PROJECT_SOURCE_DIR}/lessons/exercises ${CMAKE_COMMAND})
set_tests_properties(plugins.exercises PROPERTIES LABELS "plugins;exercises" TIMEOUT 300)
# Students' kernels with the mistakes students make (wrong_kernels/: a transposed F, NaN at rho = 0,
# rho forgotten, a lying residual, a racy sum, one cosine left out, a polygon dropped, kernels that
# throw), and the starters of new-kernel as written and filled in from their TODO comments
# (starter_fills/), built in one project: each wrong one fails the property named for its mistake,
# each filled starter passes.
add_test(NAME plugins.wrong_kernels
  COMMAND ${CMAKE_CURRENT_LIST_DIR}/wrong_kernels.sh $<TARGET_FILE:radiosity> ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/plugins_wrong_kernels ${CMAKE_CURRENT_LIST_DIR} ${CMAKE_COMMAND})
set_tests_properties(plugins.wrong_kernels PROPERTIES LABELS plugins TIMEOUT 300)
# The refused fixtures built in the tree too, for the loader's test in rad_tests
# (test_conformance.cpp, Plugins.ARefusedPluginLeavesTheRegistriesAsTheyWere): loaded into
# rad_tests itself, whose registries and support functions they must find, so rad_tests exports
# its symbols as the programs do.
set_target_properties(rad_tests PROPERTIES ENABLE_EXPORTS ON)
foreach(fixture wrong_abi duplicate)
  add_library(plugin_fixture_${fixture} MODULE ${CMAKE_CURRENT_LIST_DIR}/fixtures/${fixture}.cpp)
  target_link_libraries(plugin_fixture_${fixture} PRIVATE rad_plugin)
  set_target_properties(plugin_fixture_${fixture} PROPERTIES PREFIX "" OUTPUT_NAME ${fixture}
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/plugin_fixtures)
  add_dependencies(rad_tests plugin_fixture_${fixture})
endforeach()
target_compile_definitions(rad_tests PRIVATE RAD_PLUGIN_FIXTURES_DIR="${CMAKE_CURRENT_BINARY_DIR}/plugin_fixtures")
