// `radiosity new-kernel STAGE NAME [--dir DIR]`: a starter folder for a student's kernel, built
// outside the tree as a plug-in (kernels/core/plugin.h):
//   NAME.cpp        the kernel: its doc block, declared parameters and the stage's interface
//                   filled in, the lines a student writes marked TODO (it compiles and runs,
//                   and does nothing useful yet: for a solver, Jacobi without its gather);
//   CMakeLists.txt  find_package(radiosity) and radiosity_add_plugin(NAME NAME.cpp): NAME.so;
//   README.md       the two commands: build it, and `radiosity --plugin ... check STAGE:NAME`.
// STAGE: solver, mesher, form-factors, display. DIR defaults to ./NAME; an existing folder
// that is not empty is refused, and so is a NAME that a kernel of the stage already has (before
// anything is written: its plug-in would be refused when loaded).
//
// `radiosity new-kernel --exercise NAME [--dir DIR]` copies the exercise lessons/exercises/NAME
// (its kernel, CMakeLists.txt and sheets, not its reference lines) to DIR (default
// ./exercise_NAME) with a README.md of the commands, so that a student's work lives outside the
// project's tree (which may be a read-only install: PREFIX/share/radiosity/exercises there).
// Exit status: 0 written, 2 bad input (one line).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace rad::cli {

struct NewKernelOptions {
    std::string stage, name, dir;
    std::string exercise;  // --exercise NAME: copy that exercise instead of writing a starter
};

void addNewKernelOptions(CLI::App& command, NewKernelOptions& options);
int runNewKernelCommand(const NewKernelOptions& options);

}  // namespace rad::cli
