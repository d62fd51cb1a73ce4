# The Monte Carlo point-pairs exercise as a plug-in: exercise_montecarlo_pairs.so (lessons/exercises/README.md).
cmake_minimum_required(VERSION 3.25)
project(exercise_montecarlo_pairs LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
find_package(radiosity REQUIRED)   # -Dradiosity_DIR=<the project's build folder>
radiosity_add_plugin(exercise_montecarlo_pairs exercise_montecarlo_pairs.cpp)
