# The command-line front end `radiosity` (headless: no VTK, no window).
find_package(CLI11 REQUIRED)
add_executable(radiosity radiosity_main.cpp)
target_link_libraries(radiosity PRIVATE rad_kernels CLI11::CLI11)
