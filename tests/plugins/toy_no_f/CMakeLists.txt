# A toy method that stores no form-factor matrix, as a plug-in (tests/sandbox/run_gui_plugins.sh):
# on_the_fly_jacobi.so and, from the same file with TOY_VERSION=2, on_the_fly_jacobi_v2.so, which
# registers the same name with another summary and statistics (the sandbox's reload test copies
# it over the first while the sandbox watches the folder), and on_the_fly_jacobi_clash.so, which
# also registers `jacobi` (a name the program has: its reload is refused).
cmake_minimum_required(VERSION 3.25)
project(toy_no_f LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
find_package(radiosity REQUIRED)
radiosity_add_plugin(on_the_fly_jacobi on_the_fly_jacobi.cpp)
radiosity_add_plugin(on_the_fly_jacobi_v2 on_the_fly_jacobi.cpp)
target_compile_definitions(on_the_fly_jacobi_v2 PRIVATE TOY_VERSION=2)
radiosity_add_plugin(on_the_fly_jacobi_clash clash.cpp)
