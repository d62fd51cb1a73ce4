find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB RAD_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(rad_tests ${RAD_TEST_SOURCES})
target_link_libraries(rad_tests PRIVATE rad_kernels GTest::gtest_main)
target_compile_definitions(rad_tests PRIVATE
  RAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RAD_BINARY_DIR="${PROJECT_BINARY_DIR}")
gtest_discover_tests(rad_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
