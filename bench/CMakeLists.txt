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
