// `radiosity new-kernel STAGE NAME [--dir DIR]`: a starter folder for a student's kernel, built
// outside the tree as a plug-in (kernels/core/plugin.h):
//   NAME.cpp        the kernel: its doc block, declared parameters and the stage's interface
//                   filled in, the lines a student writes marked TODO (it compiles and runs,
//                   and does nothing useful yet: for a solver, Jacobi without its gather);
//   CMakeLists.txt  find_package(radiosity) and radiosity_add_plugin(NAME NAME.cpp): NAME.so;
//   README.md       the two commands: build it, and `radiosity --plugin ... check STAGE:NAME`.
// STAGE: solver, mesher, form-factors, display. DIR defaults to ./NAME; an existing folder
// that is not empty is refused. Exit status: 0 written, 2 bad input (one line).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace rad::cli {

struct NewKernelOptions {
    std::string stage, name, dir;
};

void addNewKernelOptions(CLI::App& command, NewKernelOptions& options);
int runNewKernelCommand(const NewKernelOptions& options);

}  // namespace rad::cli
