# The core library: data types, registries, the driver and one file per kernel.
# An OBJECT library, so that every kernel's one-line registration survives linking:
# its objects go into each program directly, never through an archive that the linker
# may skip. A new kernel file in a stage folder is picked up when CMake re-runs.
file(GLOB_RECURSE RAD_KERNEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(rad_kernels OBJECT ${RAD_KERNEL_SOURCES})
target_include_directories(rad_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rad_kernels PUBLIC glm::glm Eigen3::Eigen TBB::tbb
  nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader embree)
# The exact form factors are a reference: keep their rounding independent of whether the
# CPU fuses multiply-adds (-march=native), so the same input gives the same digits.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/core/form_factor_math.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# Fuzzing builds: coverage for libFuzzer in the code under test (the ASan runtime provides
# the hooks when a program is not a fuzzer).
if(RAD_BUILD_FUZZERS)
  target_compile_options(rad_kernels PRIVATE -fsanitize=fuzzer-no-link)
endif()
