// The report of a lesson run headless: DIR/report.md with the title, the narration of each
// step in the chosen language, its figures, a table of the measured numbers, and the claim
// with whether it held.
#pragma once

#include <filesystem>

#include "lessons/lesson.h"
#include "lessons/runner.h"

namespace rad::lessons {

void writeReport(const std::filesystem::path& file, const Lesson& lesson, const Outcome& outcome, Language language,
                 int threads_used);

}  // namespace rad::lessons
