// Command line (CLI11) and preset files of the sandbox.
#include "options.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "accuracy/reference.h"
#include "core/errors.h"

namespace fs = std::filesystem;

namespace sandbox {

std::string defaultScenePath() { return std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json"; }

std::vector<std::string> sceneFiles() {
    std::vector<std::string> out;
    std::error_code error;
    const fs::path root = fs::path(RAD_SOURCE_DIR) / "scenes";
    for (const auto& folder : fs::directory_iterator(root, error)) {
        if (!folder.is_directory()) continue;
        for (const auto& file : fs::directory_iterator(folder.path(), error))
            if (file.path().extension() == ".json" && !rad::isReferenceFile(file.path()))
                out.push_back(file.path().string());
    }
    std::sort(out.begin(), out.end());
    return out;
}

int parseCommandLine(int argc, char** argv, Options& o) {
    CLI::App app{"radiosity-sandbox: the radiosity pipeline, step by step, in a window"};
    std::string positional;
    app.add_option("scene_file", positional, "scene file (.json or .obj); default: the Cornell box");
    app.add_option("--scene", o.scene, "scene file (same as the positional argument)");
    app.add_option("--preset", o.preset, "preset JSON file (scene, pipelines, views, stop iterations)");
    app.add_option("--mesher", o.mesher, "mesher NAME[:key=value,...]");
    app.add_option("--form-factors", o.form_factors, "form-factor kernel NAME[:key=value,...]");
    app.add_option("--solver", o.solver, "solver NAME[:key=value,...]");
    app.add_flag("--compare", o.compare, "compare mode: two pipelines side by side");
    app.add_option("--compare-mesher", o.compare_mesher, "mesher of the second pipeline");
    app.add_option("--compare-form-factors", o.compare_form_factors, "form factors of the second pipeline");
    app.add_option("--compare-solver", o.compare_solver, "solver of the second pipeline");
    auto* reference =
        app.add_option("--compare-reference", o.compare_reference,
                       "compare mode with pipeline B = pipeline A with its plug-in's kernel replaced by an in-tree "
                       "kernel of the same stage: this SPEC, or without one the stage's default (solver direct, "
                       "mesher uniform, form factors exact if nothing can block, else hemicube); colour by "
                       "'difference' to see |B_A - B_B| per element")
            ->expected(0, 1);
    app.add_option("--stop-at", o.stop_at, "iterations to stop at (the run ends at the last)")->delimiter(',');
    app.add_option("--pick", o.pick, "pick this element at start");
    app.add_option("--switch-solver", o.switch_solver, "scripted: after the first solve, switch to this solver");
    app.add_option("--switch-form-factors", o.switch_form_factors,
                   "scripted: after the first solve, switch to this form-factor kernel");
    app.add_option("--then-edit", o.then_edit,
                   "scripted: after the first solve, a live edit of pipeline A, SURFACE:emission=r,g,b, "
                   "SURFACE:reflectance=r,g,b or SURFACE:move=x,y,z (repeatable; each reconverges before the next)");
    app.add_option("--frames", o.frames, "scripted: frames to render once the pipelines stopped, then exit");
    app.add_option("--scrub-to", o.scrub_to, "scripted: once solved, replay this iteration with the scrubber");
    app.add_option("--then-scrub-to", o.then_scrub_to,
                   "scripted: after the screenshot, scrub to each of these iterations in turn (-1: the newest) and "
                   "write FILE_1.png, FILE_2.png, ... (+ .json) beside it")
        ->delimiter(',');
    app.add_option("--screenshot", o.screenshot, "scripted: PNG of the whole window at the end (+ FILE.json)");
    app.add_option("--first-scene-screenshot", o.first_scene_screenshot,
                   "scripted: PNG of the first frame that shows the scene's mesh (+ FILE.json: its stage, the seconds "
                   "since start)");
    app.add_option("--export", o.export_dir, "scripted: export the snapshot series into this folder at the end");
    app.add_option("--timeout", o.timeout_s, "scripted: give up after this many seconds (default 600)");
    app.add_option("--width", o.width, "window width")->check(CLI::Range(320, 8192));
    app.add_option("--height", o.height, "window height")->check(CLI::Range(240, 8192));
    app.add_option("--font-scale", o.font_scale, "font scale (projectors: 1.5-2)")->check(CLI::Range(0.5, 4.0));
    app.add_flag("--figure", o.figure,
                 "the lecture's figure: pipeline A above pipeline B at the --stop-at iterations (2 x 4 tiles)");
    app.add_flag("--benchmark-fps", o.benchmark_fps,
                 "scripted: UI frame rate while a solver runs (without --scene: the Cornell box at ~4000 "
                 "elements, exact form factors, Southwell)");
    app.add_option("--benchmark-target", o.benchmark_target_fps,
                   "--benchmark-fps: the frame rate to reach while solving (exit 1 below it)")
        ->check(CLI::Range(1.0, 1000.0));
    app.add_flag("--no-run", o.no_run, "do not start solving at start");
    app.add_flag("--final-gather", o.final_gather,
                 "show the final-gathered image of the shown solution (in the form-factor view's place)");
    app.add_flag("--edges", o.edges, "draw the mesh edges (the elements, e.g. a refined mesh's)");
    app.add_option("--plugin-dir", o.plugin_dir,
                   "load every .so in this folder as a plug-in and reload one when its file changes (polled once a second)");
    app.add_option("--wait-for-reload", o.wait_for_reload,
                   "scripted: after the solve, wait until this many plug-ins of --plugin-dir were reloaded and solved again");
    app.add_option("--colouring,--colour", o.colouring,
                   "colour the scene view by: radiosity, residual, unshot, emission, reflectance, form-factor, error, "
                   "error estimate (the mesher's), difference (to the other pipeline)");
    app.add_option("--reference", o.reference,
                   "the scene's reference (default: reference.json in the scene's folder, or STEM.reference.json)");
    auto* show = app.add_flag("--show-error", o.show_error,
                              "the true error curves in the convergence chart (bad input when the scene has no "
                              "usable reference)");
    app.add_flag("--no-error", o.no_error, "hide the true error curves")->excludes(show);
    app.add_option("--study", o.study, "open the study plot of this `radiosity study` folder");
    app.add_option("--lesson", o.lesson, "open this lesson (lessons/NN_slug or its lesson.json) in the narration panel");
    app.add_option("--lesson-step", o.lesson_step, "walk the lesson's steps 1..K: show, apply and measure each")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--lang", o.lang, "language of the lessons: en or cs")->check(CLI::IsMember({"en", "cs"}));
    for (const char* other : {"--compare", "--compare-mesher", "--compare-form-factors", "--compare-solver"})
        reference->excludes(app.get_option(other));
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "radiosity-sandbox: " << e.what() << " (see radiosity-sandbox --help)\n";
        return 2;
    }
    o.compare_with_reference = reference->count() > 0;
    if (!positional.empty()) {
        if (!o.scene.empty() && o.scene != positional) {
            std::cerr << "radiosity-sandbox: two scenes given (" << positional << ", " << o.scene << ")\n";
            return 2;
        }
        o.scene = positional;
    }
    return -1;
}

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& what) { throw rad::UserError(file + ": " + what); }

void checkKeys(const std::string& file, const std::string& where, const nlohmann::json& object,
               const std::set<std::string>& valid) {
    if (!object.is_object()) fail(file, where + " must be an object");
    for (const auto& [key, value] : object.items()) {
        if (valid.count(key)) continue;
        std::string list;
        for (const std::string& v : valid) list += (list.empty() ? "" : ", ") + v;
        fail(file, "unknown key '" + key + "' in " + where + "; valid keys: " + list);
    }
}

// SPEC: a string, or {"kernel": NAME, key: value, ...} turned into NAME:key=value,...
std::string specOf(const std::string& file, const std::string& where, const nlohmann::json& value) {
    if (value.is_string()) return value.get<std::string>();
    if (!value.is_object() || !value.contains("kernel") || !value["kernel"].is_string())
        fail(file, where + " must be \"NAME:key=value,...\" or an object with \"kernel\"");
    std::string out = value["kernel"].get<std::string>();
    bool first = true;
    for (const auto& [key, v] : value.items()) {
        if (key == "kernel") continue;
        std::string text;
        if (v.is_string()) text = v.get<std::string>();
        else if (v.is_boolean()) text = v.get<bool>() ? "true" : "false";
        else if (v.is_number_integer()) text = std::to_string(v.get<long long>());
        else if (v.is_number()) {
            std::ostringstream s;
            s.precision(12);
            s << v.get<double>();
            text = s.str();
        } else fail(file, where + "." + key + " must be a number, a boolean or a word");
        out += (first ? ":" : ",") + key + "=" + text;
        first = false;
    }
    return out;
}

void readStages(const std::string& file, const std::string& where, const nlohmann::json& block, std::string& mesher,
                std::string& form_factors, std::string& solver) {
    checkKeys(file, where, block, {"mesher", "form_factors", "solver"});
    if (block.contains("mesher") && mesher.empty()) mesher = specOf(file, where + ".mesher", block["mesher"]);
    if (block.contains("form_factors") && form_factors.empty())
        form_factors = specOf(file, where + ".form_factors", block["form_factors"]);
    if (block.contains("solver") && solver.empty()) solver = specOf(file, where + ".solver", block["solver"]);
}

}  // namespace

void applyPreset(const std::string& path, Options& o, const Options& cli) {
    std::ifstream in(path);
    if (!in) fail(path, "cannot open file");
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
        fail(path, std::string("not valid JSON (") + e.what() + ")");
    }
    checkKeys(path, "the preset", j, {"description", "scene", "pipeline", "compare", "views", "stop_at", "pick"});
    if (j.contains("scene") && cli.scene.empty()) {
        if (!j["scene"].is_string()) fail(path, "scene must be a path");
        fs::path scene = j["scene"].get<std::string>();
        if (scene.is_relative()) {
            const fs::path beside = fs::path(path).parent_path() / scene;
            scene = fs::exists(beside) ? beside : fs::path(RAD_SOURCE_DIR) / scene;
        }
        o.scene = scene.lexically_normal().string();
    }
    if (j.contains("pipeline")) readStages(path, "pipeline", j["pipeline"], o.mesher, o.form_factors, o.solver);
    if (j.contains("compare")) {
        o.compare = true;
        readStages(path, "compare", j["compare"], o.compare_mesher, o.compare_form_factors, o.compare_solver);
    }
    if (j.contains("views")) {
        const auto& v = j["views"];
        checkKeys(path, "views", v,
                  {"scene", "form_factors", "convergence", "colouring", "smooth", "edges", "exposure", "font_scale",
                   "figure", "true_error"});
        auto flag = [&](const char* key, bool& target) {
            if (!v.contains(key)) return;
            if (!v[key].is_boolean()) fail(path, std::string("views.") + key + " must be true or false");
            target = v[key].get<bool>();
        };
        flag("scene", o.show_scene);
        flag("form_factors", o.show_form_factors);
        flag("convergence", o.show_convergence);
        flag("smooth", o.smooth);
        if (!cli.edges) flag("edges", o.edges);
        if (!cli.figure) flag("figure", o.figure);
        if (v.contains("true_error")) {
            bool shown = true;
            flag("true_error", shown);
            o.true_error = shown;
        }
        if (v.contains("colouring") && cli.colouring == Options().colouring) {
            if (!v["colouring"].is_string()) fail(path, "views.colouring must be a word");
            o.colouring = v["colouring"].get<std::string>();
        }
        if (v.contains("exposure")) {
            if (!v["exposure"].is_number() || v["exposure"].get<double>() <= 0)
                fail(path, "views.exposure must be a positive number");
            o.exposure = v["exposure"].get<double>();
        }
        if (v.contains("font_scale") && cli.font_scale == 1.0) {
            if (!v["font_scale"].is_number()) fail(path, "views.font_scale must be a number");
            o.font_scale = std::clamp(v["font_scale"].get<double>(), 0.5, 4.0);
        }
    }
    if (j.contains("stop_at") && cli.stop_at.empty()) {
        if (!j["stop_at"].is_array()) fail(path, "stop_at must be a list of iterations");
        o.stop_at.clear();
        for (const auto& k : j["stop_at"]) {
            if (!k.is_number_integer() || k.get<long>() < 0) fail(path, "stop_at must list iterations >= 0");
            o.stop_at.push_back(k.get<long>());
        }
    }
    if (j.contains("pick") && cli.pick < 0) {
        if (!j["pick"].is_number_integer()) fail(path, "pick must be an element id");
        o.pick = j["pick"].get<long>();
    }
}

}  // namespace sandbox
