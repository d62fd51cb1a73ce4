# Headless charts and images to PNG (figures/chart.h): a software canvas, stb_truetype and
# stb_image_write (their implementations compiled privately into figures/*.cpp), no VTK.
# Only the kernels' include directory, not rad_kernels itself: linking an OBJECT library
# would add the kernels' objects a second time to every program that links both.
file(GLOB RAD_FIGURES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/figures/*.cpp)
add_library(rad_figures STATIC ${RAD_FIGURES_SOURCES})
target_include_directories(rad_figures PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/kernels)
target_include_directories(rad_figures SYSTEM PUBLIC /usr/include/stb)

# The command-line front end `radiosity` (headless: no VTK, no window).
find_package(CLI11 REQUIRED)
# The exports (`radiosity export`, and the sandbox's Export): a solve folder read back, the glTF
# bake (Debian's libtinygltf-dev, a shared library) and the web page, which inlines sandbox/web's
# pinned three.js, read at export time. No VTK. Like rad_figures, only the kernels' include
# directory (the programs that link it link rad_kernels themselves).
set(RAD_EXPORT_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cli/gltf_bake.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cli/web_page.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/cli/solve_folder.cpp)
find_package(TinyGLTF REQUIRED)
add_library(rad_export STATIC ${RAD_EXPORT_SOURCES})
target_include_directories(rad_export PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/kernels)
target_link_libraries(rad_export PUBLIC TinyGLTF::TinyGLTF rad_lessons)
target_compile_definitions(rad_export PRIVATE RAD_WEB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/web")

file(GLOB RAD_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
list(REMOVE_ITEM RAD_CLI_SOURCES ${RAD_EXPORT_SOURCES})
add_executable(radiosity radiosity_main.cpp ${RAD_CLI_SOURCES})
target_link_libraries(radiosity PRIVATE rad_kernels CLI11::CLI11 rad_export)
target_link_libraries(radiosity PRIVATE rad_figures)
target_include_directories(radiosity PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Plug-ins (kernels/core/plugin.h) resolve the registries and the kernels' support functions to
# the program's copy: export its symbols (-rdynamic). Installed for students' kernels.
set_target_properties(radiosity PROPERTIES ENABLE_EXPORTS ON)
install(TARGETS radiosity RUNTIME DESTINATION bin)
# The exercises, for `radiosity new-kernel --exercise NAME` to copy out of an install (cli/new_kernel.h).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/lessons/exercises DESTINATION share/radiosity)

# The windowed sandbox `radiosity-sandbox`: one GLFW window, Dear ImGui panels, VTK views
# rendered into framebuffer objects (see gui/app.h). Only this target includes VTK or ImGui.
if(RAD_BUILD_SANDBOX)
  find_package(VTK 9 REQUIRED COMPONENTS
    CommonCore CommonColor CommonDataModel CommonExecutionModel
    RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation
    RenderingContextOpenGL2 RenderingUI InteractionStyle ChartsCore ViewsContext2D)
  find_package(glfw3 3.3 REQUIRED)
  find_package(OpenGL REQUIRED)
  find_package(GLEW REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)

  file(GLOB RAD_SANDBOX_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gui/*.cpp)
  add_executable(radiosity-sandbox ${RAD_SANDBOX_SOURCES})
  target_include_directories(radiosity-sandbox PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/gui /usr/include/imgui/backends)
  target_link_libraries(radiosity-sandbox PRIVATE rad_kernels CLI11::CLI11 ${VTK_LIBRARIES}
    PkgConfig::IMGUI glfw GLEW::GLEW OpenGL::GL rad_lessons rad_export)
  target_compile_definitions(radiosity-sandbox PRIVATE RAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  vtk_module_autoinit(TARGETS radiosity-sandbox MODULES ${VTK_LIBRARIES})
  set_target_properties(radiosity-sandbox PROPERTIES ENABLE_EXPORTS ON)  # plug-ins, as for radiosity

  # The pixel checker of the gui tests (stb_image only, no VTK).
  add_executable(sandbox-screenshot-check tools/screenshot_check.cpp)
  target_include_directories(sandbox-screenshot-check PRIVATE /usr/include/stb)
  target_link_libraries(sandbox-screenshot-check PRIVATE nlohmann_json::nlohmann_json stb)
  # Mouse input through the X server for the gui tests (Xlib only).
  find_package(X11 REQUIRED)
  add_executable(sandbox-x-input tools/x_input.cpp)
  target_link_libraries(sandbox-x-input PRIVATE X11::X11)

  if(RAD_BUILD_TESTS)
    enable_testing()
    include(${PROJECT_SOURCE_DIR}/tests/sandbox/gui_tests.cmake)
  endif()
endif()

# The lesson runner (lessons/*.cpp): the lesson format, the runner on the driver, headless
# figures (scene images by rays, charts) and the report. No VTK, no ImGui: `radiosity lesson`
# links it, and the sandbox's lesson panel will. Like rad_figures, only the kernels' include
# directory (the programs that link it link rad_kernels themselves).
file(GLOB RAD_LESSONS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lessons/*.cpp)
add_library(rad_lessons STATIC ${RAD_LESSONS_SOURCES})
target_include_directories(rad_lessons PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/kernels)
target_link_libraries(rad_lessons PUBLIC rad_figures glm::glm TBB::tbb nlohmann_json::nlohmann_json embree Eigen3::Eigen)
target_link_libraries(radiosity PRIVATE rad_lessons)
target_compile_definitions(radiosity PRIVATE RAD_LESSONS_DIR="${PROJECT_SOURCE_DIR}/lessons")
