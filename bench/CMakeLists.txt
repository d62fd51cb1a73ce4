# Benchmarks: every bench_*.cpp is a program that prints each figure as a ratio to a
# baseline measured in the same run (these machines are shared and noisy).
# `bench/run` runs them all.
file(GLOB RAD_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source ${RAD_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE rad_kernels)
  target_compile_definitions(${name} PRIVATE RAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endforeach()

# The short matrix of every method on its defaults (bench_methods.cpp): the Cornell box and two
# furnaces, every mesher x solver on the default form factors. It fails on a target missed by a
# run that bench/methods_known_failures.txt does not list (issue 22 mends those).
if(RAD_BUILD_TESTS)
  add_test(NAME bench.methods_short COMMAND bench_methods --short --check)
  set_tests_properties(bench.methods_short PROPERTIES LABELS "methods" TIMEOUT 900)
endif()
