# `radiosity export` (issue 27): the glTF read back with tinygltf and compared with the solve
# output read with VTK (test_gltf_export.cpp), and the Khronos glTF validator on the export
# of every shipped scene (validate_scenes.sh; sandbox/web's pinned gltf-validator, installed
# by .ci/install-deps).
find_package(TinyGLTF REQUIRED)
add_executable(gltf_export_tests ${CMAKE_CURRENT_LIST_DIR}/test_gltf_export.cpp)
target_link_libraries(gltf_export_tests PRIVATE rad_kernels rad_lessons TinyGLTF::TinyGLTF ${VTK_LIBRARIES} GTest::gtest_main)
target_include_directories(gltf_export_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
vtk_module_autoinit(TARGETS gltf_export_tests MODULES ${VTK_LIBRARIES})
target_compile_definitions(gltf_export_tests PRIVATE
  RAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RAD_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(gltf_export_tests radiosity)
gtest_discover_tests(gltf_export_tests TEST_PREFIX export. DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
add_test(NAME export.gltf_validator_every_scene
  COMMAND ${CMAKE_CURRENT_LIST_DIR}/validate_scenes.sh $<TARGET_FILE:radiosity> ${CMAKE_CURRENT_BINARY_DIR}/gltf_validator_scenes)
set_tests_properties(export.gltf_validator_every_scene PROPERTIES TIMEOUT 300 LABELS export)
