find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB RAD_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(rad_tests ${RAD_TEST_SOURCES})
target_link_libraries(rad_tests PRIVATE rad_kernels GTest::gtest_main)
target_link_libraries(rad_tests PRIVATE rad_figures)
target_compile_definitions(rad_tests PRIVATE
  RAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RAD_BINARY_DIR="${PROJECT_BINARY_DIR}")
gtest_discover_tests(rad_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# VTK reads what the writers wrote (no display needed for reading).
find_package(VTK COMPONENTS CommonCore CommonDataModel IOXML REQUIRED)
add_executable(vtp_check vtp_check.cpp)
target_link_libraries(vtp_check PRIVATE ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS vtp_check MODULES ${VTK_LIBRARIES})
add_test(NAME cli.solve_cornell_box_empty_opens_in_vtk
  COMMAND ${CMAKE_COMMAND} -DRADIOSITY=$<TARGET_FILE:radiosity> -DVTP_CHECK=$<TARGET_FILE:vtp_check>
          -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cornell_box_empty_out
          -P ${CMAKE_CURRENT_SOURCE_DIR}/solve_and_read.cmake)
# The brute-force references of the exact form factors: rounding independent of fused
# multiply-adds, like the kernel they check (kernels/CMakeLists.txt).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/test_form_factor_math.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

if(RAD_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# The lessons: the runner's format tests (test_lessons.cpp) and every lesson as a test.
target_link_libraries(rad_tests PRIVATE rad_lessons)
include(${CMAKE_CURRENT_SOURCE_DIR}/lessons/lessons.cmake)

# Students' kernels as plug-ins, end to end (new-kernel, build, check, refusals).
include(${CMAKE_CURRENT_SOURCE_DIR}/plugins/plugins.cmake)

include(${CMAKE_CURRENT_SOURCE_DIR}/export/export.cmake)
