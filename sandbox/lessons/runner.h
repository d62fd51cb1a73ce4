// Runs a lesson (lesson.h) on the driver, step by step: each step changes the pipeline, takes
// its actions (run, run until, step K, reset, pick), measures its quantities and, when asked
// for figures, renders what its "show" names (scene images by rays, the convergence chart, a
// chart of measured series). The claim is then checked over the measured quantities. No GUI
// code: `radiosity lesson` uses it headless, the sandbox's lesson panel step by step.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/driver.h"
#include "figures/chart.h"
#include "lessons/lesson.h"

namespace rad::lessons {

struct RunnerOptions {
    Language language = Language::en;
    std::filesystem::path figures;  // where the figures go (empty: none are drawn)
    std::function<void(const std::string& line)> log;  // a line per run of a step
    std::function<void(const std::string& stage, double fraction)> progress;
    std::function<void(const std::string& message)> warn;
    // Cancels the lesson: every run the runner starts takes this token, so runStep() throws
    // rad::Cancelled within about a second of cancel() (the driver checks it between form-factor
    // rows and solver iterations, the runner between actions and runs). A cancelled runner is
    // spent: what it measured so far stays in outcome(); make a new one to measure again.
    CancelToken cancel;
};

struct Figure {
    std::string file;  // relative to RunnerOptions::figures
    std::string caption;
};

struct StepOutcome {
    std::vector<Figure> figures;
    double seconds = 0.0;
};

struct Outcome {
    std::map<std::string, Value> values;  // every measured quantity by name
    std::vector<StepOutcome> steps;
    bool held = false;
    std::string explanation;  // the claim's comparisons with their numbers
    double seconds = 0.0;
};

class LessonRunner {
public:
    LessonRunner(const Lesson& lesson, RunnerOptions options);
    ~LessonRunner();

    std::size_t steps() const { return lesson_.steps.size(); }
    std::size_t next() const { return next_; }  // the step runStep() runs next
    // Runs the next step (steps run in order: each starts where the one before left the pipeline).
    // Throws rad::Cancelled when RunnerOptions::cancel is cancelled, before or while it runs.
    void runStep();
    // After the last step: evaluates the claim.
    bool checkClaim();
    // Every step, then the claim.
    const Outcome& runAll();

    const Outcome& outcome() const { return outcome_; }
    Driver* driver();  // the current pipeline (null before the first step that sets a scene)

private:
    struct State;
    struct Tile;
    struct RunHistory;
    double measureRun(const Node& call, const std::string& where);
    void throwIfCancelled() const {
        if (options_.cancel.cancelled()) throw Cancelled();
    }
    std::vector<Tile> sceneTiles(const Step& step, const std::string& run_caption);
    void drawFigures(std::size_t k, const std::vector<std::vector<Tile>>& tiles, const std::vector<RunHistory>& histories,
                     StepOutcome& result);

    const Lesson& lesson_;
    RunnerOptions options_;
    std::unique_ptr<State> state_;
    std::size_t next_ = 0;
    Outcome outcome_;
};

// The chart of a step's measured series (its show.chart), as the headless figures draw it and
// the sandbox shows it: each y against x, with fitted power laws where asked. Throws UserError
// naming the step when it shows no chart or a series is not measured yet.
fig::Chart measuredChart(const Step& step, const std::map<std::string, Value>& values, Language language);

}  // namespace rad::lessons
