cmake_minimum_required(VERSION 3.25)
# C is required: Debian's VTK links VTK::mpi -> MPI::MPI_C.
project(radiosity_sandbox VERSION 0.1 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(RAD_BUILD_TESTS "Build the tests" ON)
option(RAD_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(RAD_BUILD_SANDBOX "Build the windowed sandbox (VTK, ImGui, GLFW)" ON)
# libFuzzer targets for the scene readers and the kernel-spec parser (clang only; the asan
# preset turns it on): the kernels get coverage instrumentation, tests/fuzz/ the targets.
option(RAD_BUILD_FUZZERS "Build the libFuzzer targets and run them as tests (clang)" OFF)
if(RAD_BUILD_FUZZERS AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RAD_BUILD_FUZZERS needs clang (libFuzzer): configure with CMAKE_CXX_COMPILER=clang++, "
                      "or use the asan preset")
endif()

find_package(glm REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(CLI11 REQUIRED)
find_package(embree 3 REQUIRED)

add_compile_options(-Wall -Wextra -fopenmp-simd)
# sqrt and friends need not set errno (nothing here reads it): lets loops with sqrt vectorise.
# Results are unchanged (IEEE sqrt either way).
add_compile_options(-fno-math-errno)
# The programs are built where they run (README, CI): let the compiler use this CPU's
# vector units (the gathering sweeps and the rasteriser are written for SIMD).
option(RAD_NATIVE_ARCH "Compile for the build machine's CPU (-march=native)" ON)
if(RAD_NATIVE_ARCH)
  add_compile_options(-march=native)
endif()

add_subdirectory(kernels)
# The package for kernels built outside the tree as plug-ins (find_package(radiosity)).
include(cmake/radiosity_package.cmake)
add_subdirectory(sandbox)
if(RAD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RAD_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
