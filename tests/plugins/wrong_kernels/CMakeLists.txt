# Students' kernels with the mistakes students make, each a plug-in (tests/plugins/wrong_kernels.sh,
# which copies the starters of `radiosity new-kernel`, as written and filled in, beside them so
# that one configure and one build make them all). Every .cpp here is one plug-in of its name.
cmake_minimum_required(VERSION 3.25)
project(wrong_kernels LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
find_package(radiosity REQUIRED)
file(GLOB kernels CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source ${kernels})
  get_filename_component(name ${source} NAME_WE)
  radiosity_add_plugin(${name} ${source})
endforeach()
