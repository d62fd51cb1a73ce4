// The sandbox's command line and its presets.
//
//   radiosity-sandbox [SCENE] [--scene FILE] [--preset FILE]
//                     [--mesher SPEC] [--form-factors SPEC] [--solver SPEC]
//                     [--compare] [--compare-mesher/--compare-form-factors/--compare-solver SPEC]
//                     [--compare-reference [SPEC]]
//                     [--stop-at N,N,...] [--pick ID] [--switch-solver SPEC] [--switch-form-factors SPEC]
//                     [--then-edit SURFACE:emission=r,g,b|reflectance=r,g,b|move=x,y,z ...]
//                     [--frames N] [--scrub-to N] [--then-scrub-to N,N,...] [--screenshot FILE] [--first-scene-screenshot FILE] [--export DIR] [--timeout S]
//                     [--width W] [--height H] [--font-scale F] [--figure] [--benchmark-fps [--benchmark-target FPS]] [--no-run] [--edges] [--final-gather]
//                     [--colouring WORD] [--reference FILE] [--show-error | --no-error] [--study DIR]
//                     [--lesson lessons/NN_slug] [--lesson-step K] [--lang en|cs]
//                     [--plugin FILE.so] [--plugin-dir DIR] [--wait-for-reload N]
//
// --plugin-dir DIR watches a folder of plug-ins (plugin_watch.h): each .so there is loaded at
// start, and reloaded when its file changes (the pipelines that use its kernels are cancelled and
// go on with the new code). In scripted mode --wait-for-reload N waits, after the first solve, for
// N reloads and the solves after them (it says so on stderr once: "waiting for N plug-in reloads").
//
// --compare-reference [SPEC] compares a plug-in's kernel with the reference (compare_reference.h):
// compare mode, pipeline B being pipeline A with every plug-in kernel replaced by an in-tree kernel
// of its stage: SPEC for the stage whose registry has its name, the stage's default for the others
// (solver direct, mesher uniform, form factors exact if nothing can block, else hemicube). Pipeline
// A must run a plug-in's kernel (bad input otherwise). --colouring difference then colours both
// scene views by |B_A - B_B|, and the state JSON has the difference ("difference": max, mean).
//
// --lesson opens a lesson's narration panel (lesson_panel.h) at its first step; --lesson-step K
// walks it: steps 1 to K in turn, each shown, applied to pipeline A and measured, waiting for
// both before the next (in scripted mode the state JSON lists what each step showed). --lang
// picks the language of the lesson titles and narration (the Language menu switches it).
//
// The true error (accuracy.h): with a usable reference (the scene's reference.json, or
// --reference FILE) the convergence chart shows every run's error curves; --no-error hides
// them, --show-error insists on them (bad input, exit 2, when the scene has no usable
// reference). --colouring error colours the scene view by the error per element. --study DIR
// opens the study plot of a `radiosity study` folder.
//
// Scripted mode (any of --frames, --screenshot, --export, --benchmark-fps): the pipelines
// run, and once every one has stopped (finished, at its last stop iteration, or failed) the
// sandbox applies --switch-* (and solves again), then each --then-edit in turn (a live edit of
// pipeline A, reconverged before the next: edit_panel.h), points the scrubber at --scrub-to (the
// last snapshot at or before that iteration; follow latest off), renders N more frames, writes the
// screenshot (plus FILE.json: every view's rectangle, the pipelines' state and the visible
// elements' screen positions) and the export; with --then-scrub-to it then scrubs to each
// iteration listed in turn (a refining run: back before a refinement and forward again) and
// writes FILE_1.png, FILE_2.png, ... with their JSON; and exits: 0, 2 for bad input (one line
// naming the file), 3 for a numerical failure.
//
// A preset is a JSON file (sandbox/presets/):
//   { "description": "...",                                  (optional)
//     "scene": "../../scenes/cornell_box/cornell_box.json",  (relative to the preset)
//     "pipeline": { "mesher": SPEC, "form_factors": SPEC, "solver": SPEC },   (each optional)
//     "compare":  { "mesher": SPEC, "form_factors": SPEC, "solver": SPEC },   (optional: opens
//                   compare mode; a missing stage copies the first pipeline's)
//     "views": { "scene": true, "form_factors": true, "convergence": true,
//                "colouring": "radiosity", "smooth": false, "edges": false,
//                "exposure": 2.5, "font_scale": 1.0,
//                "figure": true, "true_error": true },      (each optional; figure: the
//                   lecture's figure layout, pipeline A above B at the stop_at iterations;
//                   true_error: the error curves, when the scene has a reference)
//     "stop_at": [1, 2, 24, 100],                           (optional)
//     "pick": 10 }                                          (optional)
// SPEC is "NAME:key=value,..." or {"kernel": "NAME", "key": value, ...}, as in scene files.
// Unknown keys are errors that list the valid ones. The command line overrides the preset.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace sandbox {

struct Options {
    std::string scene;
    std::string preset;
    std::string mesher, form_factors, solver;
    bool compare = false;
    std::string compare_mesher, compare_form_factors, compare_solver;
    bool compare_with_reference = false;  // --compare-reference [SPEC] (SPEC in compare_reference, may be empty)
    std::string compare_reference;
    std::vector<long> stop_at;
    long pick = -1;
    std::string switch_solver, switch_form_factors;
    long frames = -1;
    long scrub_to = -1;
    std::vector<std::string> then_edit;  // --then-edit SURFACE:emission=r,g,b ...: live edits after the first solve (edit_panel.h)
    std::vector<long> then_scrub_to;  // after the screenshot: more, FILE_1.png, ... (-1: the newest)
    std::string screenshot, export_dir;
    // PNG (+ FILE.json) of the first frame whose scene view shows the mesh, however far the
    // pipeline is then (its stage is in the JSON, with the seconds since the sandbox started).
    std::string first_scene_screenshot;
    double timeout_s = 600;
    int width = 1600, height = 900;
    double font_scale = 1.0;
    bool benchmark_fps = false;
    double benchmark_target_fps = 30;  // --benchmark-target: below it the benchmark exits 1
    bool no_run = false;
    bool final_gather = false;  // --final-gather: the final-gather view in the form-factor view's place
    std::string plugin_dir;     // --plugin-dir DIR: a watched folder of plug-ins (plugin_watch.h)
    long wait_for_reload = 0;   // --wait-for-reload N: scripted, wait for N reloads of --plugin-dir's plug-ins
    // From a preset's "views".
    bool show_scene = true, show_form_factors = true, show_convergence = true;
    std::string colouring = "radiosity";
    bool smooth = false, edges = false;
    bool figure = false;  // the figure layout (figure_view.h)
    std::optional<double> exposure;
    // The true error (accuracy.h).
    std::string reference;           // empty: the scene's own (rad::defaultReferencePath)
    bool show_error = false;         // --show-error: the error curves, or exit 2 without a reference
    bool no_error = false;           // --no-error: hide them
    std::optional<bool> true_error;  // a preset's views.true_error
    std::string study;               // --study DIR: open its study plot
    // Lessons (lesson_panel.h).
    std::string lesson;              // --lesson FOLDER: open it
    long lesson_step = 0;            // --lesson-step K: walk steps 1..K (0: none run)
    std::string lang = "en";         // --lang en|cs

    bool scripted() const {
        return frames >= 0 || !screenshot.empty() || !export_dir.empty() || benchmark_fps || !first_scene_screenshot.empty();
    }
};

// Parses argv (CLI11). Returns an exit code to end with (help: 0, bad usage: 2), or -1 to go on.
int parseCommandLine(int argc, char** argv, Options& options);
// Fills what the preset names and the command line left open; throws rad::UserError
// "FILE: what is wrong" for a bad preset.
void applyPreset(const std::string& path, Options& options, const Options& from_command_line);
// The scene when none is given: the Cornell box of the source tree.
std::string defaultScenePath();
// Every scene file under the source tree's scenes/ (for the scene picker).
std::vector<std::string> sceneFiles();

}  // namespace sandbox
