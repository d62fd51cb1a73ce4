// Placeholder until the lesson runner lands (sandbox/lessons/); replaced by its front end.
#include "cli/lesson_command.h"

#include "core/errors.h"

namespace rad::cli {

void addLessonOptions(CLI::App& command, LessonOptions& options) {
    command.add_option("lesson", options.lesson, "lesson folder");
    command.add_flag("--list", options.list, "list the lessons");
}

int runLessonCommand(const LessonOptions&) { throw UserError("radiosity lesson: the lesson runner is not built yet"); }

}  // namespace rad::cli
