// A lesson: one claim of the lecture, shown step by step and checked by measurement.
// lessons/NN_slug/lesson.json is read into a Lesson here (checked completely before anything
// runs: unknown keys, missing scenes, kernel SPECs, expressions and the names they use are
// errors naming the file and line); runner.h runs it. No GUI code: the command `radiosity
// lesson` and the sandbox's lesson panel both use it. The format is documented in
// lessons/README.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/types.h"
#include "lessons/expression.h"

namespace rad::lessons {

enum class Language { en, cs };
Language parseLanguage(const std::string& text);  // "en" | "cs", else UserError
const char* code(Language language);

// A text in both languages.
struct Text {
    std::string en, cs;
    const std::string& in(Language language) const { return language == Language::cs ? cs : en; }
    bool empty() const { return en.empty() && cs.empty(); }
};

// What a step does to the solver, in order.
struct Action {
    enum class Kind {
        run,        // solve until converged or max_iterations (from B = E when not begun)
        run_until,  // advance until `iteration` is reached or the residual is at most `residual`
        step,       // advance `count` iterations
        reset,      // back to B = E (iteration 0), the mesh and form factors kept
        pick,       // select `element` (its form factors are what the form_factors view shows)
        edit        // a live edit of `surface` (Driver::editSurface / moveSurface): the solve goes on from there
    };
    Kind kind = Kind::run;
    long iteration = -1;   // run_until
    double residual = -1;  // run_until
    long count = 0;        // step
    long element = -1;     // pick
    std::string surface;   // edit: the surface's name
    std::optional<Rgb> emission, reflectance;  // edit: new B_e, new rho
    std::optional<Vec3> move;                  // edit: the surface moved by this offset
    std::string where;     // file:line
};

// A chart of measured series: y against x, one line per y.
struct ChartSpec {
    std::string x;
    std::vector<std::string> y;
    bool log_x = true, log_y = true;
    bool fit = false;  // draw the fitted power law of each y (dashed)
    Text title, x_label, y_label;
};

// What to show: recorded for the sandbox (the views to open, the one pointed at, the colouring,
// the camera) and used by the headless runner for its figures.
struct Show {
    std::vector<std::string> views;  // scene, form_factors, convergence, chart
    std::string point_at;            // the view to highlight (one of views)
    std::string colouring = "radiosity";  // radiosity, unshot, form_factors, elements
    // flat, smooth (Gouraud), or a display kernel's SPEC (core/display.h, e.g.
    // "final_gather:samples=32"): the scene images show what that kernel's radiosityAt() gives.
    std::string display = "flat";
    std::optional<Camera> camera;         // default: the scene's
    double exposure = 0.0;                // 0: from the scene (its mean radiosity is mid-grey)
    std::vector<long> iterations;         // scene images at these iterations (default: the last)
    std::vector<std::string> runs;        // the convergence view: runs by label (default: this step's)
    std::optional<ChartSpec> chart;
    Text title;
    int width = 400, height = 400;        // a scene image, pixels
};

// One measured quantity: a name and the expression that measures it.
struct Measure {
    std::string name;
    Expression expression;
    Text text;  // what it is, for the report's table
    std::string where;
};

// The kernels and scene a step sets; each stays until a later step changes it.
struct PipelineChange {
    std::optional<std::string> scene;  // resolved relative to the lesson file
    std::optional<std::string> mesher, form_factors, solver, effects;  // SPECs; effects: auto | all
};

struct Step {
    Text narration;
    std::string label;  // names the runs of the step (legends, the convergence view)
    PipelineChange pipeline;
    std::vector<nlohmann::json> series;  // one run per value, "{x}" in the pipeline replaced by it
    std::vector<Action> actions;
    Show show;
    std::vector<Measure> measure;  // after the actions of each run (a series step: one value per run)
    std::vector<Measure> derive;   // once after the step, over what has been measured
    // A display kernel's SPEC (core/display.h): error(probes) and error(probes_max) of this
    // step measure the B(x) it reconstructs (empty: Gouraud, the error measure's own).
    std::string display;
    // Each run made this many times, each from a fresh pipeline (a new driver: the mesh, the form
    // factors and the solve again), every measure the least of its values: the deterministic ones
    // are equal, and a time is the one least disturbed by other work on the machine.
    int repeats = 1;
    std::string where;
};

struct Claim {
    Expression check;
    Text text;
    std::string where;
};

struct Lesson {
    std::filesystem::path file, folder;
    std::string slug;  // the folder's name, NN_slug
    int number = 0;    // NN
    Text title, narration;
    std::uint64_t seed = 1;
    int threads = 0;  // 0: every core
    std::vector<Step> steps;
    Claim claim;
    // Every measured quantity's name, in the order it is measured, and whether it is a series.
    std::vector<std::pair<std::string, bool>> quantities;
};

// Reads and checks lessons/NN_slug/lesson.json (or the folder): throws UserError "FILE:LINE: what".
Lesson loadLesson(const std::filesystem::path& path);

// The lesson folders under `root` (NN_slug with a lesson.json), in order.
std::vector<std::filesystem::path> listLessons(const std::filesystem::path& root);

// The functions of a run that a step's `measure` may use, e.g. "time(form_factors)".
struct RunFunction {
    std::string name;
    std::vector<std::string> words;  // allowed words of the first argument (empty: none taken)
    std::string signature, doc;
};
const std::vector<RunFunction>& runFunctions();

// A pipeline SPEC or scene path with "{x}" replaced by a series value.
std::string substitute(const std::string& text, const nlohmann::json& x);
std::string seriesText(const nlohmann::json& x);

}  // namespace rad::lessons
