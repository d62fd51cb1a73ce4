// `radiosity lesson`: the headless front end of the lesson runner (lessons/runner.h).
#include "cli/lesson_command.h"

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli/interrupt.h"
#include "cli/progress.h"
#include "core/errors.h"
#include "lessons/lesson.h"
#include "lessons/report.h"
#include "lessons/runner.h"

namespace fs = std::filesystem;

namespace rad::cli {

void addLessonOptions(CLI::App& command, LessonOptions& options) {
    command.add_option("lesson", options.lesson, "lesson folder lessons/NN_slug (or its lesson.json)");
    command.add_option("--lang", options.lang, "language of the narration, titles and figures: en or cs")
        ->check(CLI::IsMember({"en", "cs"}));
    command.add_option("--out", options.out, "folder for report.md and the figures (default lesson-out/NN_slug)");
    command.add_flag("--list", options.list, "list the lessons: number, folder, title");
    command.add_flag("--quiet", options.quiet, "no progress lines");
}

namespace {

// The folder the lessons are in: the one given, ./lessons, or the source tree's.
fs::path lessonsRoot(const std::string& given) {
    if (!given.empty()) return given;
    if (fs::is_directory("lessons")) return "lessons";
    return RAD_LESSONS_DIR;
}

}  // namespace

int runLessonCommand(const LessonOptions& options) {
    const lessons::Language language = lessons::parseLanguage(options.lang);
    if (options.list) {
        const fs::path root = lessonsRoot(options.lesson);
        const auto folders = lessons::listLessons(root);
        if (folders.empty()) throw UserError(root.string() + ": no lessons (folders NN_slug with a lesson.json)");
        for (const fs::path& folder : folders) {
            const lessons::Lesson lesson = lessons::loadLesson(folder);
            std::printf("%02d  %-28s %s\n", lesson.number, lesson.slug.c_str(), lesson.title.in(language).c_str());
        }
        return 0;
    }
    if (options.lesson.empty()) throw UserError("radiosity lesson: name a lesson folder (lessons/NN_slug), or --list");
    const lessons::Lesson lesson = lessons::loadLesson(options.lesson);
    const fs::path out = options.out.empty() ? fs::path("lesson-out") / lesson.slug : fs::path(options.out);
    std::error_code error;
    const bool out_existed = fs::exists(out, error);
    fs::create_directories(out, error);
    if (error || !fs::is_directory(out)) throw UserError(out.string() + ": cannot create the output folder");
    // The figures (stepK_*.png) in the folder.
    auto removeFigures = [&out] {
        std::error_code ignored;
        for (const auto& entry : fs::directory_iterator(out, ignored)) {
            const std::string name = entry.path().filename().string();
            if (entry.is_regular_file() && name.rfind("step", 0) == 0 && entry.path().extension() == ".png")
                fs::remove(entry.path(), ignored);
        }
    };
    removeFigures();  // an earlier run's would be listed by nobody

    ProgressLine progress(options.quiet);
    lessons::RunnerOptions runner_options;
    runner_options.language = language;
    runner_options.figures = out;
    if (!options.quiet) runner_options.log = [&](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
    runner_options.progress = [&](const std::string& stage, double fraction) { progress(stage, fraction); };
    runner_options.warn = [&](const std::string& message) {
        if (!options.quiet) std::fprintf(stderr, "warning: %s\n", message.c_str());
    };
    if (!options.quiet) std::fprintf(stderr, "%02d %s\n", lesson.number, lesson.title.in(language).c_str());
    runner_options.cancel = interruptToken();  // Ctrl-C: the runner stops within about a second
    lessons::LessonRunner runner(lesson, runner_options);
    try {
        runner.runAll();
    } catch (const Cancelled&) {
        // Nothing half-written: the figures of this run go, and the folder if this run made it.
        if (out_existed) {
            removeFigures();
            fs::remove(out / "report.md", error);  // an earlier run's, whose figures are gone
        } else {
            fs::remove_all(out, error);
        }
        throw;
    }
    const lessons::Outcome& outcome = runner.outcome();
    lessons::writeReport(out / "report.md", lesson, outcome, language, lesson.threads);
    std::fprintf(stderr, "%s: %s (%.1f s); wrote %s\n",
                 outcome.held ? (language == lessons::Language::cs ? "tvrzení platí" : "the claim held")
                              : (language == lessons::Language::cs ? "tvrzení neplatí" : "the claim did not hold"),
                 outcome.explanation.c_str(), outcome.seconds, (out / "report.md").string().c_str());
    return outcome.held ? 0 : 1;
}

}  // namespace rad::cli
