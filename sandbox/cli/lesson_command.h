// `radiosity lesson`: runs a lesson of lessons/ headless and writes its report and figures.
//   radiosity lesson lessons/NN_slug [--lang en|cs] [--out DIR]
//   radiosity lesson --list [--lang en|cs]
// Exit status: 0 when the lesson's claim held, 1 when it did not, 2 for bad input.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace rad::cli {

struct LessonOptions {
    std::string lesson;       // a lesson folder (or its lesson.json)
    std::string lang = "en";  // en | cs
    std::string out;          // default: lesson-out/NN_slug
    bool list = false, quiet = false;
};

void addLessonOptions(CLI::App& command, LessonOptions& options);
int runLessonCommand(const LessonOptions& options);

}  // namespace rad::cli
