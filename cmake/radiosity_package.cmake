# The CMake package `radiosity`, for kernels built outside the tree as plug-ins (issue 15,
# kernels/core/plugin.h). A student's CMakeLists.txt says
#
#     find_package(radiosity REQUIRED)            # -Dradiosity_DIR=<build folder> or an install
#     radiosity_add_plugin(my_jacobi my_jacobi.cpp)
#
# and gets a MODULE library compiled against the kernels' headers only: its references to the
# registries and the support functions resolve, when `radiosity --plugin` loads it, to the
# program's one copy (the programs are linked with ENABLE_EXPORTS, sandbox/CMakeLists.txt).
# The target radiosity::plugin carries the include folders, C++20, and the headers' own
# dependencies (glm, Eigen, nlohmann_json, TBB), and Embree's include folder for the kernels that
# trace rays (formfactors/embree_scene.h includes embree3/rtcore.h): its headers only, since the
# rtc functions a plug-in calls are those of the Embree the program is linked with.
include(CMakePackageConfigHelpers)

add_library(rad_plugin INTERFACE)
set_target_properties(rad_plugin PROPERTIES EXPORT_NAME plugin)
target_include_directories(rad_plugin INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/kernels>
  $<INSTALL_INTERFACE:include/radiosity>)
target_compile_features(rad_plugin INTERFACE cxx_std_20)
target_link_libraries(rad_plugin INTERFACE glm::glm Eigen3::Eigen TBB::tbb nlohmann_json::nlohmann_json)
target_include_directories(rad_plugin INTERFACE $<TARGET_PROPERTY:embree,INTERFACE_INCLUDE_DIRECTORIES>)
# The same floating-point and CPU options as the kernels in the tree, so that a student's kernel
# and the reference it is compared with are compiled alike.
target_compile_options(rad_plugin INTERFACE -fno-math-errno $<$<BOOL:${RAD_NATIVE_ARCH}>:-march=native>)
add_library(radiosity::plugin ALIAS rad_plugin)

set(RAD_PACKAGE_VERSION_FILE ${PROJECT_BINARY_DIR}/radiosityConfigVersion.cmake)
write_basic_package_version_file(${RAD_PACKAGE_VERSION_FILE} VERSION ${PROJECT_VERSION} COMPATIBILITY ExactVersion)

# In the build folder: the headers of the source tree, the program in bin/.
export(TARGETS rad_plugin NAMESPACE radiosity:: FILE ${PROJECT_BINARY_DIR}/radiosityTargets.cmake)
set(RAD_CONFIG_EXECUTABLE ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/radiosity)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/radiosityConfig.cmake.in
  ${PROJECT_BINARY_DIR}/radiosityConfig.cmake INSTALL_DESTINATION ${PROJECT_BINARY_DIR} PATH_VARS RAD_CONFIG_EXECUTABLE)
configure_file(${CMAKE_CURRENT_LIST_DIR}/radiosityPlugin.cmake ${PROJECT_BINARY_DIR}/radiosityPlugin.cmake COPYONLY)

# In an install (`cmake --install BUILD --prefix P`): the headers under include/radiosity, the
# package under lib/cmake/radiosity, the program in bin/ (sandbox/CMakeLists.txt installs it).
set(RAD_INSTALL_CMAKE_DIR lib/cmake/radiosity)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/kernels/ DESTINATION include/radiosity FILES_MATCHING PATTERN "*.h")
install(TARGETS rad_plugin EXPORT radiosityTargets)
install(EXPORT radiosityTargets NAMESPACE radiosity:: DESTINATION ${RAD_INSTALL_CMAKE_DIR})
set(RAD_CONFIG_EXECUTABLE bin/radiosity)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/radiosityConfig.cmake.in
  ${PROJECT_BINARY_DIR}/install-config/radiosityConfig.cmake INSTALL_DESTINATION ${RAD_INSTALL_CMAKE_DIR}
  PATH_VARS RAD_CONFIG_EXECUTABLE)
install(FILES ${PROJECT_BINARY_DIR}/install-config/radiosityConfig.cmake ${RAD_PACKAGE_VERSION_FILE}
              ${CMAKE_CURRENT_LIST_DIR}/radiosityPlugin.cmake
        DESTINATION ${RAD_INSTALL_CMAKE_DIR})
