// The sandbox application: window, frame loop, panels, layout and scripted mode.
#include "app.h"

#include <dlfcn.h>

#include <GL/glew.h>
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>
#include <vtkCamera.h>

#include "core/geometry.h"
#include "io/output.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;

namespace sandbox {

namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kDefaultMesher = rad::DefaultKernels::mesher;
constexpr const char* kDefaultFormFactors = rad::DefaultKernels::form_factors;
constexpr const char* kDefaultSolver = rad::DefaultKernels::solver;

std::string pick(const std::string& given, const std::optional<std::string>& from_scene, const char* fallback) {
    if (!given.empty()) return given;
    if (from_scene) return *from_scene;
    return fallback;
}

std::string megabytes(double bytes) {
    char text[32];
    std::snprintf(text, sizeof text, "%.1f MB", bytes / 1e6);
    return text;
}

// The snapshot with the largest iteration <= `iteration` (the first one if none).
std::shared_ptr<const rad::Snapshot> atIteration(const std::vector<std::shared_ptr<const rad::Snapshot>>& history,
                                                 long iteration) {
    std::shared_ptr<const rad::Snapshot> best;
    for (const auto& s : history)
        if (s->iteration <= iteration) best = s;
    return best ? best : (history.empty() ? nullptr : history.front());
}

nlohmann::json rectJson(const Rect& r) { return {r[0], r[1], r[2], r[3]}; }

}  // namespace

App::App(Options options) : options_(std::move(options)) {
    // The watched plug-ins first: --solver may name one of their kernels.
    if (!options_.plugin_dir.empty()) plugin_watch_ = std::make_unique<PluginWatch>(options_.plugin_dir);
    if (options_.benchmark_fps) {
        // ~4000 elements of the Cornell box; shooting, so rows are computed as they are shot.
        if (options_.scene.empty()) options_.scene = defaultScenePath();
        if (options_.mesher.empty()) options_.mesher = "uniform:max_edge=0.0275";  // 4021 elements
        if (options_.solver.empty()) options_.solver = "southwell:tolerance=0";
        if (options_.form_factors.empty()) options_.form_factors = "exact";  // as measured since session 1
        if (options_.frames < 0) options_.frames = 300;
    }
    if (options_.scene.empty()) options_.scene = defaultScenePath();
    scene_ = std::make_shared<rad::Scene>(rad::loadScene(options_.scene));
    scene_path_text_ = options_.scene;
    const PipelineSpec a{pick(options_.mesher, scene_->pipeline.mesher, kDefaultMesher),
                         pick(options_.form_factors, scene_->pipeline.form_factors, kDefaultFormFactors),
                         pick(options_.solver, scene_->pipeline.solver, kDefaultSolver)};
    sides_[0].pipeline = std::make_unique<Pipeline>("A", scene_, a);
    sides_[0].pipeline->setStopAt(options_.stop_at);
    if (options_.compare) {
        const PipelineSpec b{options_.compare_mesher.empty() ? a.mesher : options_.compare_mesher,
                             options_.compare_form_factors.empty() ? a.form_factors : options_.compare_form_factors,
                             options_.compare_solver.empty() ? a.solver : options_.compare_solver};
        sides_[1].pipeline = std::make_unique<Pipeline>("B", scene_, b);
        sides_[1].pipeline->setStopAt(options_.stop_at);
        compare_ = true;
    }
    // Check the scripted switches now: a bad spec is the user's to fix, before any window.
    if (!options_.switch_solver.empty()) rad::chooseKernel<rad::Solver>(options_.switch_solver, "--switch-solver");
    if (!options_.switch_form_factors.empty())
        rad::chooseKernel<rad::FormFactorKernel>(options_.switch_form_factors, "--switch-form-factors");
    for (const std::string& text : options_.then_edit) {
        const ScriptedEdit edit = parseScriptedEdit(text);
        std::string names;
        bool found = false;
        for (const rad::Surface& surface : scene_->surfaces) {
            found = found || surface.name == edit.surface;
            names += (names.empty() ? "" : ", ") + surface.name;
        }
        if (!found)
            throw rad::UserError("--then-edit " + text + ": no surface '" + edit.surface + "' in " + scene_->path +
                                 "; its surfaces: " + names);
    }
    for (Side& side : sides_) {
        if (!side.pipeline) continue;
        const PipelineSpec s = side.pipeline->spec();
        side.mesher.load(s.mesher);
        side.form_factors.load(s.form_factors);
        side.solver.load(s.solver);
    }
    font_scale_ = float(options_.font_scale);
    show_scene_ = options_.show_scene;
    show_ff_ = options_.show_form_factors;
    show_gather_ = options_.final_gather;
    show_convergence_ = options_.show_convergence;
    show_figure_ = options_.figure;
    display_.smooth = options_.smooth;
    display_.edges = options_.edges;
    // A colouring by the first word(s) of its name: "radiosity", "residual", "error", ...
    bool colouring_known = false;
    for (int c = 0; c < int(std::size(kColouringNames)) && !colouring_known; ++c)
        if (!options_.colouring.empty() && std::string(kColouringNames[c]).rfind(options_.colouring, 0) == 0) {
            display_.colouring = Colouring(c);
            colouring_known = true;
        }
    if (!colouring_known)
        throw rad::UserError("--colouring " + options_.colouring +
                             ": unknown (or a preset's views.colouring); valid: radiosity, residual, unshot, emission, "
                             "reflectance, form-factor, error, error estimate");
    if (options_.exposure) display_.exposure = *options_.exposure;
    scene_files_ = sceneFiles();
    if (options_.pick >= 0) sides_[0].picked = sides_[1].picked = options_.pick;

    // The true error: on when the scene has a usable reference (not while measuring the frame
    // rate, unless asked); --show-error makes a missing one the user's to fix.
    loadReference();
    show_error_ = !options_.no_error && options_.true_error.value_or(!options_.benchmark_fps || options_.show_error);
    if (options_.show_error) {
        show_error_ = true;
        if (!reference_.usable()) throw rad::UserError("--show-error: " + reference_.status);
    }
    const fs::path default_study = fs::path(RAD_SOURCE_DIR) / "docs" / "study";
    std::error_code ignored;
    study_path_text_ = fs::is_directory(default_study, ignored) ? default_study.string() : std::string("study");
    if (!options_.study.empty()) {
        study_.load(options_.study);  // a bad folder is the user's to fix, before any window
        study_path_text_ = options_.study;
        show_study_ = true;
    }
    // A lesson: read and checked now (a bad one is the user's to fix, exit 2, before any window).
    lessons_.setLanguage(rad::lessons::parseLanguage(options_.lang));
    if (!options_.lesson.empty()) {
        fs::path lesson = options_.lesson;
        std::error_code error;
        if (!fs::exists(lesson, error) && lesson.is_relative() && fs::exists(fs::path(RAD_SOURCE_DIR) / lesson, error))
            lesson = fs::path(RAD_SOURCE_DIR) / lesson;
        lessons_.open(lesson);
        const std::size_t steps = lessons_.lesson().steps.size();
        if (options_.lesson_step > long(steps))
            throw rad::UserError("--lesson-step " + std::to_string(options_.lesson_step) + ": " +
                                 lessons_.lesson().file.string() + " has " + std::to_string(steps) + " steps");
        if (options_.lesson_step > 0) walk_next_ = 0;
    } else if (options_.lesson_step > 0) {
        throw rad::UserError("--lesson-step needs --lesson FOLDER");
    }
}

App::~App() {
    for (Side& side : sides_) side.pipeline.reset();  // joins the workers first
    closeWindow();
}

namespace {

// Sanitizer builds only: Mesa unloads its software driver (swrast_dri.so, and with it
// libLLVM) when the display closes, before LeakSanitizer reports at exit; the driver's
// own allocations then show as leaks in an "<unknown module>" that no suppression can
// name. Holding a reference keeps the driver mapped, so the named suppressions of
// tests/sanitizers/lsan.supp apply to it and every other leak is still reported.
#if defined(__SANITIZE_ADDRESS__)
#define RAD_ADDRESS_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RAD_ADDRESS_SANITIZER 1
#endif
#endif
void keepMesaDriverMappedForLeakSanitizer() {
#ifdef RAD_ADDRESS_SANITIZER
    for (const char* path : {"/usr/lib/x86_64-linux-gnu/dri/swrast_dri.so", "/usr/lib/dri/swrast_dri.so"})
        if (dlopen(path, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE)) break;
#endif
}

}  // namespace

bool App::openWindow() {
    keepMesaDriverMappedForLeakSanitizer();
    glfwSetErrorCallback([](int code, const char* text) { std::fprintf(stderr, "glfw error %d: %s\n", code, text); });
    if (!glfwInit()) return false;
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 2);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GL_TRUE);
    glfwWindowHint(GLFW_DEPTH_BITS, 24);
    glfwWindowHint(GLFW_STENCIL_BITS, 8);
    const std::string title = "radiosity sandbox - " + scene_->name;
    window_ = glfwCreateWindow(options_.width, options_.height, title.c_str(), nullptr, nullptr);
    if (!window_) {
        glfwTerminate();
        return false;
    }
    glfwMakeContextCurrent(window_);
    glfwSwapInterval(options_.scripted() ? 0 : 1);
    glewExperimental = GL_TRUE;
    if (glewInit() != GLEW_OK) return false;
    clearGlErrors();  // glewInit on a core profile leaves GL_INVALID_ENUM behind

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // layout is computed, nothing to remember
    LessonPanel::loadFonts();
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(window_, true);
    ImGui_ImplOpenGL3_Init("#version 150");

    // VTK views need the context current: create them now.
    for (Side& side : sides_) side.view = std::make_unique<SceneView>();
    sides_[0].view->setSceneCamera(scene_->camera);
    sides_[1].view->shareCamera(sides_[0].view->sharedCamera());  // linked cameras
    ff_view_ = std::make_unique<FormFactorView>();
    gather_ = std::make_unique<FinalGatherView>();
    ff_view_->scene().shareCamera(sides_[0].view->sharedCamera());
    convergence_ = std::make_unique<ConvergenceView>();
    figure_ = std::make_unique<FigureView>(sides_[0].view->sharedCamera());
    figure_->setIterations(sides_[0].pipeline->stopAt());
    return true;
}

void App::closeWindow() {
    if (!window_) return;
    sides_[0].view.reset();
    sides_[1].view.reset();
    ff_view_.reset();
    gather_.reset();  // stops its render, frees its texture while the GL context lives
    convergence_.reset();
    figure_.reset();
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(window_);
    glfwTerminate();
    window_ = nullptr;
}

int App::run() {
    if (!openWindow()) {
        std::fprintf(stderr,
                     "radiosity-sandbox: cannot open a window on display '%s'; run it under a virtual X server: "
                     "xvfb-run -a -s \"-screen 0 1920x1080x24\" build/bin/radiosity-sandbox [SCENE]\n",
                     std::getenv("DISPLAY") ? std::getenv("DISPLAY") : "");
        return 1;
    }
    start_time_ = Clock::now();
    // With a lesson open, pipeline A waits for the lesson's steps.
    if (!options_.no_run && !options_.benchmark_fps && !lessons_.isOpen())
        for (Side& side : sides_)
            if (side.pipeline) side.pipeline->run();
    last_frame_time_ = Clock::now();
    while (!glfwWindowShouldClose(window_)) {
        glfwPollEvents();
        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGui::GetIO().FontGlobalScale = font_scale_;
        ImGui::NewFrame();
        if (walk_next_ >= 0) lessonWalk();
        frame();
        ImGui::Render();
        int w = 0, h = 0;
        glfwGetFramebufferSize(window_, &w, &h);
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glViewport(0, 0, w, h);
        glDisable(GL_SCISSOR_TEST);
        glClearColor(0.08f, 0.08f, 0.09f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
        if (screenshot_now_ && !options_.screenshot.empty()) {
            screenshot_now_ = false;
            glFinish();
            try {
                // --then-scrub-to's shots beside the first: FILE_1.png, FILE_2.png, ...
                fs::path shot = options_.screenshot;
                if (then_scrubbed_ > 0)
                    shot = shot.parent_path() / (shot.stem().string() + "_" + std::to_string(then_scrubbed_) +
                                                 shot.extension().string());
                std::error_code ignored;
                if (shot.has_parent_path()) fs::create_directories(shot.parent_path(), ignored);
                writePng(shot.string(), readWindow(w, h));
                writeState(fs::path(shot).replace_extension(".json").string());
            } catch (const rad::UserError& e) {
                script_error_ = e.what();
            }
        }
        glfwSwapBuffers(window_);
        ++frame_count_;
        const auto now = Clock::now();
        if (bench_measuring_) bench_frame_s_.push_back(std::chrono::duration<double>(now - last_frame_time_).count());
        last_frame_time_ = now;
        if (options_.scripted() && scriptStep()) break;
    }
    const int status = exitStatus();
    for (Side& side : sides_) side.pipeline.reset();
    closeWindow();
    return status;
}

// ---- Polling --------------------------------------------------------------------------

void App::pollPlugins() {
    if (!plugin_watch_) return;
    auto nameOf = [](const std::string& spec) { return spec.substr(0, spec.find(':')); };
    for (const PluginWatch::Change& change : plugin_watch_->poll()) {
        if (change.loaded) continue;  // new kernels: the kernel lists show them from now on
        // The pipelines that use one of its kernels are cancelled first: their code is being replaced.
        const auto kernels = plugin_watch_->kernelsOf(change.file);
        std::array<std::array<bool, 3>, 2> stages{};
        std::array<bool, 2> uses{}, resume{};
        for (std::size_t k = 0; k < 2; ++k) {
            if (!sides_[k].pipeline) continue;
            const PipelineSpec spec = sides_[k].pipeline->spec();
            for (const auto& [stage, name] : kernels) {
                stages[k][0] = stages[k][0] || (stage == rad::Mesher::kStage && nameOf(spec.mesher) == name);
                stages[k][1] = stages[k][1] || (stage == rad::FormFactorKernel::kStage && nameOf(spec.form_factors) == name);
                stages[k][2] = stages[k][2] || (stage == rad::Solver::kStage && nameOf(spec.solver) == name);
            }
            uses[k] = stages[k][0] || stages[k][1] || stages[k][2];
            if (uses[k]) resume[k] = sides_[k].pipeline->cancelForReload();
        }
        try {
            plugin_watch_->reload(change.file);
            std::fprintf(stderr, "radiosity-sandbox: %s: reloaded\n", change.file.c_str());
        } catch (const rad::UserError& e) {
            std::fprintf(stderr, "radiosity-sandbox: %s\n", e.what());  // the previous version goes on
        }
        for (std::size_t k = 0; k < 2; ++k) {
            if (!uses[k]) continue;
            Side& side = sides_[k];
            try {
                side.pipeline->kernelsReloaded(stages[k][0], stages[k][1], stages[k][2], resume[k]);
                side.message.clear();
            } catch (const rad::UserError& e) {
                side.message = e.what();
            }
            const PipelineSpec spec = side.pipeline->spec();
            side.mesher.load(spec.mesher);
            side.form_factors.load(spec.form_factors);
            side.solver.load(spec.solver);
        }
    }
}

void App::poll() {
    pollPlugins();
    const auto now = Clock::now();
    const bool live_due = now - last_live_update_ > std::chrono::duration<double>(1.0 / live_updates_per_second_);
    if (live_due) last_live_update_ = now;
    for (int k = 0; k < 2; ++k) {
        Side& side = sides_[std::size_t(k)];
        if (!side.pipeline || (k == 1 && !compare_)) continue;
        const PipelineStatus status = side.pipeline->status();
        const std::shared_ptr<const rad::Mesh> mesh = side.pipeline->mesh();
        if (mesh && !side.exposure_set) {
            side.exposure_set = true;
            if (k == 0 && !options_.exposure) display_.exposure = defaultExposure(*mesh);
        }
        if (mesh && !pick_applied_ && options_.pick >= 0 && k == 0) {
            pickElement(options_.pick);
            // A method with elements of its own (hierarchical leaves) has the element once it publishes them.
            pick_applied_ = side.picked >= 0;
        }
        // While following a running solve, refresh at most live_updates_per_second_.
        if (follow_latest_ && status.running && !live_due && side.shown) continue;
        side.history = side.pipeline->history(&side.history_solve);
    }
    // The scrubber: A's index picks the iteration; B follows by iteration when linked.
    Side& a = sides_[0];
    if (follow_latest_ || a.scrub >= int(a.history.size())) a.scrub = int(a.history.size()) - 1;
    a.shown = a.scrub >= 0 && a.scrub < int(a.history.size()) ? a.history[std::size_t(a.scrub)] : nullptr;
    if (compare_) {
        Side& b = sides_[1];
        if (link_scrubbers_ || follow_latest_) {
            if (follow_latest_ || !a.shown) b.shown = b.history.empty() ? nullptr : b.history.back();
            else b.shown = atIteration(b.history, a.shown->iteration);
        } else {
            if (b.scrub >= int(b.history.size()) || b.scrub < 0) b.scrub = int(b.history.size()) - 1;
            b.shown = b.scrub >= 0 ? b.history[std::size_t(b.scrub)] : nullptr;
        }
    }
    if (now - last_reference_check_ > std::chrono::seconds(2)) {
        // reference.json written (or rewritten) while the sandbox runs: use it from now on.
        last_reference_check_ = now;
        if (reference_.changedOnDisk()) loadReference();
    }
    for (int k = 0; k < (compare_ ? 2 : 1); ++k) {
        Side& side = sides_[std::size_t(k)];
        // The mesh of the snapshot shown (a refining mesher's run has several; scrubbed back,
        // the older, coarser one), else the newest (nothing solved yet).
        side.view->setMesh(shownMesh(side), side.pipeline->status().mesh_generation);
        updateAccuracy(side);
        side.view->setSnapshot(side.shown);
        updateErrorEstimate(side);
        DisplaySettings s = display_;
        side.view->setSettings(s);
        side.view->setPicked(side.picked);
        side.links.update(*side.pipeline, side.picked, side.shown, *side.view);
        char caption[256];
        // Short (the full spec is in the pipeline panel): it must fit a narrow view.
        const std::shared_ptr<const rad::Mesh> shown_mesh = shownMesh(side);
        std::snprintf(caption, sizeof caption, "%s: %s   iteration %ld   elements %zu", side.pipeline->label().c_str(),
                      solverTitle(side.pipeline->spec().solver).c_str(), side.shown ? side.shown->iteration : 0L,
                      shown_mesh ? shown_mesh->size() : std::size_t(0));
        side.view->setCaption(caption);
        side.view->setFontScale(font_scale_);
        // Colouring by F_ij of the picked element: the row is fetched again when the pick
        // or the matrix changes (a new form-factor kernel, a new mesh), and the view keeps
        // following the scrubber (setSnapshot above: caption, and the colouring it returns to).
        // The matrix is of the newest mesh: a row only while the view shows that mesh.
        const long generation = side.pipeline->status().ff_generation;
        if (display_.colouring == Colouring::FormFactorRow && side.picked >= 0 &&
            (side.picked != side.row_element || generation != side.row_generation)) {
            const FormFactorLease f = side.pipeline->formFactors(std::chrono::milliseconds(5));
            if (f && f.mesh() == shown_mesh && side.picked < long(f->size())) {
                side.row_element = side.picked;
                side.row_generation = generation;
                const auto row = f->row(std::size_t(side.picked));
                side.view->setRow({row.begin(), row.end()}, "F_ij, i = " + std::to_string(side.picked));
            } else if (!f.busy()) {
                side.view->setRow({}, "");
            }
        } else if (side.picked < 0) {
            side.row_element = -2;
        }
    }
    ff_view_->setFontScale(font_scale_);
    convergence_->setFontScale(font_scale_);
    if (show_figure_) {
        for (int k = 0; k < 2; ++k) {
            Side& side = sides_[std::size_t(k)];
            const bool used = side.pipeline && (k == 0 || compare_);
            figure_->update(k, used ? side.pipeline.get() : nullptr,
                            used ? side.pipeline->status().mesh_generation : 0, side.history, display_, font_scale_);
        }
    }
    if (formFactorsShown()) ff_view_->update(*a.pipeline, a.picked, display_, a.shown);
    if (gatherShown()) {
        // The scene view's camera, as it is now (orbited, zoomed).
        rad::Camera camera;
        vtkCamera* c = a.view->sharedCamera();
        double p[3], f[3], u[3];
        c->GetPosition(p);
        c->GetFocalPoint(f);
        c->GetViewUp(u);
        camera.position = {p[0], p[1], p[2]};
        camera.look_at = {f[0], f[1], f[2]};
        camera.up = {u[0], u[1], u[2]};
        camera.vertical_fov_degrees = c->GetViewAngle();
        gather_->update(a.shown, shownMesh(a), camera, display_);
    }
    if (show_convergence_) {
        convergence_->setShowError(show_error_ && reference_.usable());
        const long version = a.pipeline->runsVersion() + (compare_ ? sides_[1].pipeline->runsVersion() * 1000003 : 0) +
                             a.accuracy.version() * 7919 + (compare_ ? sides_[1].accuracy.version() * 104729 : 0);
        const bool running = a.pipeline->status().running || (compare_ && sides_[1].pipeline->status().running);
        if (version != a.runs_version && (!running || now - last_chart_update_ > std::chrono::milliseconds(250))) {
            a.runs_version = version;
            last_chart_update_ = now;
            std::vector<RunRecord> runs = a.pipeline->runs();
            const std::size_t runs_a = runs.size(), current_a = runs.empty() ? 0 : runs.size() - 1;
            if (compare_)
                for (RunRecord& r : sides_[1].pipeline->runs()) runs.push_back(std::move(r));
            // The error curves, run by run (B's runs follow A's in the chart).
            std::vector<std::vector<ErrorPoint>> errors(runs.size());
            for (std::size_t r = 0; r < runs.size(); ++r) {
                const Side& side = sides_[r < runs_a ? 0 : 1];
                const auto& curves = side.accuracy.curves();
                auto it = curves.find(long(r < runs_a ? r : r - runs_a));
                if (it != curves.end()) errors[r] = it->second;
            }
            const double noise = std::isfinite(a.accuracy.noiseLevel()) ? a.accuracy.noiseLevel()
                                                                         : sides_[1].accuracy.noiseLevel();
            convergence_->setRuns(runs);
            convergence_->setErrors(std::move(errors), noise);
            convergence_->setMarker(current_a, a.shown ? a.shown->iteration : -1);
        } else if (!running) {
            const std::size_t runs_a = a.pipeline->runs().size();
            convergence_->setMarker(runs_a ? runs_a - 1 : 0, a.shown ? a.shown->iteration : -1);
        }
    }
}

void App::pickElement(long id) {
    for (int k = 0; k < 2; ++k) {
        Side& side = sides_[std::size_t(k)];
        if (!side.pipeline) continue;
        const std::shared_ptr<const rad::Mesh> mesh = shownMesh(side);
        side.picked = mesh && id >= 0 && id < long(mesh->size()) ? id : -1;
    }
}

std::shared_ptr<const rad::Mesh> App::shownMesh(const Side& side) const {
    if (side.shown && side.shown->mesh) return side.shown->mesh;
    return side.pipeline ? side.pipeline->mesh() : nullptr;
}

void App::updateErrorEstimate(Side& side) {
    // The mesher's own estimate (rad::Mesher::errorEstimate) of the shown mesh and values, from
    // an instance of the pipeline's mesher made for it (the estimate depends on the mesh, the
    // values and the mesher's parameters only); computed when the shown snapshot changes.
    if (display_.colouring != Colouring::ErrorEstimate) return;
    const std::string spec = side.pipeline->spec().mesher;
    if (spec != side.estimator_spec) {
        side.estimator_spec = spec;
        side.estimate_of.reset();
        side.estimator.reset();
        try {
            const auto choice = rad::chooseKernel<rad::Mesher>(spec, "mesher");
            side.estimator = choice.entry->create(choice.params);
        } catch (const rad::UserError&) {
        }
    }
    const std::shared_ptr<const rad::Mesh> mesh = shownMesh(side);
    if (side.shown == side.estimate_of && side.estimate_of) return;
    side.estimate_of = side.shown;
    std::vector<double> estimate;
    if (side.estimator && mesh && side.shown && side.shown->radiosity.size() == mesh->size())
        estimate = side.estimator->errorEstimate(*mesh, side.shown->radiosity);
    side.estimate_available = !estimate.empty();
    side.view->setErrorEstimate(std::move(estimate));
}

// ---- The true error -------------------------------------------------------------------

void App::loadReference() {
    reference_ = SceneReference::load(*scene_, options_.reference);
    for (Side& side : sides_) {
        side.accuracy.setReference(reference_.reference);
        side.accuracy_done = false;
    }
}

void App::updateAccuracy(Side& side) {
    const std::shared_ptr<const rad::Mesh> shown_mesh = shownMesh(side);
    const rad::Mesh* mesh = shown_mesh.get();
    // A few milliseconds a frame (while solving about one snapshot of a few thousand elements,
    // a few when idle): the UI keeps its frame rate, and the curve catches up with a fast
    // solver once it has stopped.
    const bool running = side.pipeline->status().running;
    side.accuracy_done =
        !show_error_ || side.accuracy.update(mesh, side.history_solve, side.history, running ? 0.002 : 0.012);
    // The shown snapshot's error: while a solve runs, a new one at most 5 times a second.
    const auto now = Clock::now();
    const bool measure_new = !running || now - side.last_report > std::chrono::milliseconds(200);
    if (measure_new) side.last_report = now;
    const rad::ErrorReport* report = side.accuracy.reportFor(mesh, side.shown, measure_new);
    side.view->setElementErrors(report ? report->element_probe_error : std::vector<double>{});
}

void App::drawAccuracyLine(Side& side) {
    const rad::ErrorReport* report = side.accuracy.reportFor(shownMesh(side).get(), side.shown, false);
    // "(?)" first: after a wrapped line it would land beyond the wrap, out of sight.
    ImGui::TextDisabled("(?)");
    if (ImGui::IsItemHovered()) {
        ImGui::BeginTooltip();
        ImGui::PushTextWrapPos(ImGui::GetFontSize() * 30.0f);
        ImGui::TextUnformatted(("The error of the shown iteration against the scene's reference (" +
                                reference_.path.string() +
                                "): the worst relative error of a surface's mean radiosity, the area-weighted mean of "
                                "them, and the mean relative error at the reference's probe points (smooth display). "
                                "Below twice the reference's own noise an error cannot be told from zero. " +
                                reference_.status)
                                   .c_str());
        ImGui::PopTextWrapPos();
        ImGui::EndTooltip();
    }
    ImGui::SameLine();
    ImGui::PushTextWrapPos(0);
    if (report)
        ImGui::TextColored(report->surfaceMaxAtNoise() ? ImVec4(0.6f, 0.9f, 0.6f, 1) : ImVec4(1, 1, 1, 1),
                           "true error: %s", errorLine(*report, "\n").c_str());  // '.' breaks ImGui's wrap
    else if (!reference_.usable())
        ImGui::TextDisabled("%s", reference_.status.c_str());
    else if (!side.accuracy.message().empty())
        ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "%s", side.accuracy.message().c_str());
    else
        ImGui::TextDisabled("true error: nothing solved yet");
    if (report && side.pipeline->lastEdit().any)
        ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "(the scene was edited: the reference is of the scene as loaded)");
    ImGui::PopTextWrapPos();
}

// ---- The study plot -------------------------------------------------------------------

void App::loadStudy(const std::string& folder) {
    try {
        study_.load(folder);
        show_study_ = true;
        study_loaded_run_ = -1;
        study_message_.clear();
    } catch (const rad::UserError& e) {
        study_message_ = e.what();
    }
}

void App::runStudyConfiguration(std::size_t run) {
    const StudyRun& r = study_.runs()[run];
    Side& a = sides_[0];
    try {
        // Every spec checked before anything changes: a study of other kernels is refused whole.
        rad::chooseKernel<rad::Mesher>(r.mesher, "the study's mesher");
        rad::chooseKernel<rad::FormFactorKernel>(r.form_factors, "the study's form factors");
        rad::chooseKernel<rad::Solver>(r.solver, "the study's solver");
        a.pipeline->pause();  // one restart, not one per stage
        a.pipeline->wait();
        a.pipeline->setMesher(r.mesher);
        a.pipeline->setFormFactors(r.form_factors);
        a.pipeline->setSolver(r.solver);
        const PipelineSpec spec = a.pipeline->spec();
        a.mesher.load(spec.mesher);
        a.form_factors.load(spec.form_factors);
        a.solver.load(spec.solver);
        follow_latest_ = true;
        a.pipeline->run();
        study_loaded_run_ = long(run);
        study_message_ = "pipeline A runs the study's " + r.method + " (" + r.mesher + ")";
    } catch (const rad::UserError& e) {
        study_message_ = e.what();
    }
}

// ---- Frame and layout ----------------------------------------------------------------

void App::frame() {
    poll();
    const float y0 = drawMenuBar();
    const ImVec2 display(ImGui::GetIO().DisplaySize.x, ImGui::GetIO().DisplaySize.y - y0);
    const ImGuiStyle& style = ImGui::GetStyle();
    // A lesson's narration needs a wider column (the pipeline panel below it).
    const bool lesson = lessons_.isOpen();
    const float left_w = lesson ? std::clamp(display.x * 0.34f, 360.0f, 820.0f) : std::clamp(display.x * 0.27f, 280.0f, 620.0f);
    const float scrub_h = ImGui::GetFrameHeightWithSpacing() * 2 + style.WindowPadding.y * 2;
    const float right_x = left_w, right_w = display.x - left_w, right_h = display.y - scrub_h;
    const bool study = show_study_ && study_.loaded();
    const bool ff = formFactorsShown();
    const bool gather = gatherShown();
    const bool chart = lessonChartShown();
    const bool bottom = ff || study || gather || chart || show_convergence_;
    const bool top = show_scene_ || show_figure_;
    // The figure gets more of the height: two rows of tiles.
    const float top_share = show_figure_ ? 0.68f : 0.58f;
    const float top_h = !top ? 0 : bottom ? std::floor(right_h * top_share) : right_h;
    if (lesson) {
        const float lesson_h = std::floor((display.y - scrub_h) * 0.72f);
        const LessonPanel::Request request =
            lessons_.draw(ImVec2(0, y0), ImVec2(left_w, lesson_h), highlighted_ == "chart" && !lessonChartShown());
        if (request == LessonPanel::Request::Back && lessons_.shown() > 0) lessons_.show(lessons_.shown() - 1);
        if (request == LessonPanel::Request::Next) lessons_.show(lessons_.shown() + 1);
        if (request == LessonPanel::Request::RunStep) runLessonStep();
        if (request == LessonPanel::Request::Back || request == LessonPanel::Request::Next) highlighted_.clear();
        drawPipelinePanel(ImVec2(0, y0 + lesson_h), ImVec2(left_w, display.y - scrub_h - lesson_h));
    } else {
        drawPipelinePanel(ImVec2(0, y0), ImVec2(left_w, display.y - scrub_h));
    }
    if (show_figure_) {
        drawFigureWindow(ImVec2(right_x, y0), ImVec2(right_w, top_h));
    } else if (show_scene_) {
        if (compare_) {
            const float half = std::floor(right_w / 2);
            drawSceneWindow(sides_[0], 0, ImVec2(right_x, y0), ImVec2(half, top_h));
            drawSceneWindow(sides_[1], 1, ImVec2(right_x + half, y0), ImVec2(right_w - half, top_h));
        } else {
            drawSceneWindow(sides_[0], 0, ImVec2(right_x, y0), ImVec2(right_w, top_h));
        }
    }
    const float bottom_h = right_h - top_h;
    if (bottom) {
        // The study plot, when shown, takes the form-factor view's place.
        const float share = study ? 0.5f : 0.58f;  // the study plot needs less room than the form factors
        const float ff_w = ff || study || gather || chart ? (show_convergence_ ? std::floor(right_w * share) : right_w) : 0;
        if (study) drawStudyWindow(ImVec2(right_x, y0 + top_h), ImVec2(ff_w, bottom_h));
        else if (gather) drawFinalGatherWindow(ImVec2(right_x, y0 + top_h), ImVec2(ff_w, bottom_h));
        else if (chart) drawLessonChartWindow(ImVec2(right_x, y0 + top_h), ImVec2(ff_w, bottom_h));
        else if (ff) drawFormFactorWindow(ImVec2(right_x, y0 + top_h), ImVec2(ff_w, bottom_h));
        if (show_convergence_)
            drawConvergenceWindow(ImVec2(right_x + ff_w, y0 + top_h), ImVec2(right_w - ff_w, bottom_h));
    }
    drawScrubber(ImVec2(0, y0 + display.y - scrub_h), ImVec2(display.x, scrub_h));
}

static void beginFixedWindow(const char* title, ImVec2 pos, ImVec2 size, ImGuiWindowFlags extra = 0) {
    ImGui::SetNextWindowPos(pos);
    ImGui::SetNextWindowSize(size);
    ImGui::Begin(title, nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoBringToFrontOnFocus | extra);
}

void App::drawPipelineControls(Side& side) {
    Pipeline& p = *side.pipeline;
    const PipelineStatus status = p.status();
    ImGui::PushID(p.label().c_str());
    try {
        if (side.mesher.draw("mesher")) p.setMesher(side.mesher.spec());
        if (side.form_factors.draw("form factors")) p.setFormFactors(side.form_factors.spec());
        if (side.solver.draw("solver")) p.setSolver(side.solver.spec());
        side.message.clear();
    } catch (const rad::UserError& e) {
        side.message = e.what();
    }
    if (!side.message.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", side.message.c_str());

    if (status.running) {
        if (ImGui::Button("Pause")) p.pause();
    } else if (ImGui::Button("Run")) {
        p.run();
    }
    ImGui::SameLine();
    ImGui::BeginDisabled(status.running);
    if (ImGui::Button("Step")) p.step(side.steps);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 4);
    ImGui::InputScalar("##steps", ImGuiDataType_S64, &side.steps);
    side.steps = std::max(1L, side.steps);
    ImGui::EndDisabled();
    ImGui::SameLine();
    if (ImGui::Button("Reset")) p.reset();
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 9);
    if (ImGui::SliderFloat("iterations/s", &side.rate, 0, 1000, side.rate == 0 ? "unlimited" : "%.0f",
                           ImGuiSliderFlags_Logarithmic))
        p.setIterationsPerSecond(side.rate);
    helpMarker("Pace the solve to watch it converge (0: as fast as possible).");

    // Status.
    if (status.running && !status.stage.empty()) {
        char overlay[64];
        std::snprintf(overlay, sizeof overlay, "%s %.0f%%", status.stage.c_str(), 100 * status.stage_fraction);
        ImGui::ProgressBar(float(status.stage_fraction), ImVec2(-1, 0), overlay);
    }
    ImGui::Text("elements %zu   iteration %ld%s", status.elements, status.iteration,
                status.running ? "  (running)" : status.finished ? (status.summary.converged ? "  (converged)" : "  (stopped)")
                : status.stopped_at ? "  (at stop)" : "");
    ImGui::Text("residual %.3g   %.0f it/s", status.residual, status.iterations_per_second);
    if (std::isfinite(status.unshot_power)) ImGui::Text("unshot power %.4g W", status.unshot_power);
    ImGui::Text("time: mesh %.3f s, F %.3f s, solve %.3f s", status.times.mesh_s, status.times.form_factors_s,
                status.times.solve_s);
    drawAccuracyLine(side);
    if (!status.running || status.refinements > 0) {
        // Refinements of this solve: the mesh the solve is on now, and how it got there.
        const auto runs = p.runs();
        if (!runs.empty() && !runs.back().refinements.empty()) {
            std::string line = "mesh refined " + std::to_string(runs.back().refinements.size()) + "x:";
            for (const rad::RefinementRecord& r : runs.back().refinements)
                line += " " + std::to_string(r.elements_before) + " -> " + std::to_string(r.elements_after) +
                        " (it " + std::to_string(r.iteration) + ")";
            ImGui::PushTextWrapPos(0);
            ImGui::TextUnformatted(line.c_str());
            ImGui::PopTextWrapPos();
        }
    }
    if (const FormFactorLease f = p.formFactors(std::chrono::milliseconds(2)))
        ImGui::Text("F rows %zu/%zu (%s)   peak memory %s", f->rowsComputed(), f->size(),
                    megabytes(double(f->rowsComputed()) * double(f->size()) * 8).c_str(),
                    megabytes(rad::peakMemoryBytes()).c_str());
    ImGui::Text("snapshot history %zu (%s)", side.history.size(), megabytes(rad::historyBytes(side.history)).c_str());
    if (!status.effects.empty() && ImGui::TreeNodeEx("effects simulated", ImGuiTreeNodeFlags_DefaultOpen)) {
        // The scene analysis: each effect, whether it is simulated, and why.
        for (const auto& [name, decision] : status.effects) {
            ImGui::PushTextWrapPos(0);
            ImGui::TextColored(decision.simulated ? ImVec4(0.6f, 0.9f, 0.6f, 1) : ImVec4(0.7f, 0.7f, 0.7f, 1), "%s: %s",
                               name.c_str(), decision.simulated ? "yes" : "no");
            ImGui::SameLine();
            ImGui::TextDisabled("(%s)", decision.reason.c_str());
            ImGui::PopTextWrapPos();
        }
        ImGui::TreePop();
    }
    side.links.draw();
    if (!status.error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", status.error.c_str());
    for (const std::string& w : status.warnings) {
        ImGui::PushTextWrapPos(0);
        ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "warning: %s", w.c_str());
        ImGui::PopTextWrapPos();
    }
    ImGui::PopID();
}

void App::drawPipelinePanel(ImVec2 pos, ImVec2 size) {
    beginFixedWindow("Pipeline", pos, size);
    // Scene picker.
    if (ImGui::CollapsingHeader("Scene", ImGuiTreeNodeFlags_DefaultOpen)) {
        const std::string current = fs::path(scene_path_text_).filename().string();
        if (ImGui::BeginCombo("scene", scene_->name.c_str())) {
            for (const std::string& file : scene_files_)
                if (ImGui::Selectable(fs::path(file).stem().string().c_str(), file == scene_->path)) openScene(file);
            ImGui::EndCombo();
        }
        ImGui::InputText("path", &scene_path_text_);
        ImGui::SameLine();
        if (ImGui::Button("Open")) openScene(scene_path_text_);
        if (!panel_message_.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", panel_message_.c_str());
        if (!info_message_.empty()) ImGui::TextDisabled("%s", info_message_.c_str());
        bool compare = compare_;
        if (ImGui::Checkbox("compare mode (two pipelines)", &compare)) setCompare(compare);
        helpMarker("Two pipelines side by side with linked cameras and scrubbers, e.g. Gauss-Seidel (step=row) "
                   "against Southwell at iterations 1, 2, 24, 100.");
    }
    for (int k = 0; k < (compare_ ? 2 : 1); ++k) {
        const std::string title = std::string("Pipeline ") + (k == 0 ? "A" : "B");
        if (ImGui::CollapsingHeader(title.c_str(), ImGuiTreeNodeFlags_DefaultOpen)) drawPipelineControls(sides_[std::size_t(k)]);
    }
    if (!options_.then_edit.empty()) ImGui::SetNextItemOpen(true, ImGuiCond_Once);  // shown in the scripted screenshot
    if (plugin_watch_ && ImGui::CollapsingHeader("Plug-ins (watched)", ImGuiTreeNodeFlags_DefaultOpen)) plugin_watch_->draw();
    if (ImGui::CollapsingHeader("Edit surfaces (live)")) edit_panel_.draw(*sides_[0].pipeline);
    if (ImGui::CollapsingHeader("Display", ImGuiTreeNodeFlags_DefaultOpen)) {
        int colouring = int(display_.colouring);
        if (ImGui::Combo("colour by", &colouring, kColouringNames, int(std::size(kColouringNames))))
            display_.colouring = Colouring(colouring);
        if (display_.colouring == Colouring::ErrorEstimate && !sides_[0].estimate_available)
            ImGui::TextDisabled("(the mesher '%s' has no error estimate)",
                                solverTitle(sides_[0].pipeline->spec().mesher).c_str());
        float exposure = float(display_.exposure);
        ImGui::SetNextItemWidth(ImGui::GetFontSize() * 9);
        if (ImGui::SliderFloat("exposure", &exposure, 1e-3f, 1e3f, "%.4g", ImGuiSliderFlags_Logarithmic))
            display_.exposure = exposure;
        ImGui::SameLine();
        if (ImGui::Button("auto") && shownMesh(sides_[0])) display_.exposure = defaultExposure(*shownMesh(sides_[0]));
        helpMarker("B is multiplied by the exposure, tone-mapped to [0, 1] and gamma-encoded. 'auto': the ambient "
                   "estimate of a closed room's mean radiosity maps to 0.5.");
        int tone = int(display_.tone_map);
        ImGui::Combo("tone map", &tone, "clamp\0Reinhard x/(1+x)\0");
        display_.tone_map = ToneMap(tone);
        ImGui::Checkbox("smooth (Gouraud)", &display_.smooth);
        ImGui::SameLine();
        ImGui::Checkbox("mesh edges", &display_.edges);
        ImGui::Checkbox("log scale (scalars)", &display_.log_scale);
        const std::shared_ptr<const rad::Mesh> shown_a = shownMesh(sides_[0]);
        if (shown_a && !shown_a->boundaries.empty()) {
            ImGui::SameLine();
            ImGui::Checkbox("boundaries", &display_.boundaries);
            helpMarker("The discontinuity mesher's boundaries (shadow and contact lines on the receivers, "
                       "Mesh::boundaries) drawn as lines over the scene: no element straddles one.");
        }
        ImGui::Checkbox("scene", &show_scene_);
        ImGui::SameLine();
        ImGui::Checkbox("form factors", &show_ff_);
        ImGui::SameLine();
        ImGui::Checkbox("convergence", &show_convergence_);
        ImGui::SameLine();
        ImGui::Checkbox("final gather", &show_gather_);
        ImGui::Checkbox("lecture figure (A above B at the stop iterations)", &show_figure_);
        helpMarker("The figure layout: a tile per pipeline and stop iteration (the preset's stop_at, else 1, 2, 24, "
                   "100), drawn from the snapshot history, in place of the scene views. Export writes it as "
                   "figure.png.");
        ImGui::SetNextItemWidth(ImGui::GetFontSize() * 9);
        ImGui::SliderFloat("font scale", &font_scale_, 0.5f, 3.0f, "%.2f");
        helpMarker("Larger text for projectors (ImGui FontGlobalScale).");
        if (ff_view_->hasHemicube()) {
            const int kernel_n = ff_view_->kernelResolution();
            if (kernel_n > 0) {
                if (ImGui::Checkbox("hemicube N as the kernel's", &ff_view_->follow_kernel) && ff_view_->follow_kernel)
                    ff_view_->setHemicubeResolution(std::min(kernel_n, 512));
                helpMarker("On: the hemicube picture is the item buffer at the resolution the hemicube kernel "
                           "used for F (up to 512). Off: any N, to see aliasing change with resolution.");
            }
            if (kernel_n == 0 || !ff_view_->follow_kernel) {
                int n = ff_view_->hemicubeResolution();
                ImGui::SetNextItemWidth(ImGui::GetFontSize() * 9);
                if (ImGui::SliderInt("hemicube N", &n, 8, 512)) ff_view_->setHemicubeResolution(n & ~1);
            }
        }
        long picked = sides_[0].picked;
        ImGui::SetNextItemWidth(ImGui::GetFontSize() * 6);
        if (ImGui::InputScalar("picked element", ImGuiDataType_S64, &picked, nullptr, nullptr, nullptr,
                               ImGuiInputTextFlags_EnterReturnsTrue))
            pickElement(picked);
    }
    if (ImGui::CollapsingHeader("Study", ImGuiTreeNodeFlags_DefaultOpen)) {
        ImGui::InputText("study folder", &study_path_text_);
        if (ImGui::Button("Load study")) loadStudy(study_path_text_);
        helpMarker("A folder written by `radiosity study` (its study.csv): every run's worst surface error against "
                   "its wall time, one colour per method, and the Pareto front. Hover a point for its "
                   "configuration; click it to load that configuration into pipeline A and run it. The plot takes "
                   "the form-factor view's place.");
        if (study_.loaded()) {
            ImGui::SameLine();
            ImGui::Checkbox("show the plot", &show_study_);
        }
        if (!study_message_.empty() && !(show_study_ && study_.loaded()))
            ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", study_message_.c_str());
    }
    if (ImGui::CollapsingHeader("Export", ImGuiTreeNodeFlags_DefaultOpen)) {
        ImGui::InputText("folder", &export_dir_text_);
        if (ImGui::Button("Export snapshot series")) exportAll(export_dir_text_);
        helpMarker("Per snapshot: PNG of the scene view and .vtp (+ snapshots.pvd); convergence.csv, "
                   "elements.csv and solution.vtp of the shown iteration; a PNG of every view.");
        if (ImGui::Button("Screenshot: scene")) saveViewPng(export_dir_text_, "scene");
        ImGui::SameLine();
        if (ImGui::Button("form factors")) saveViewPng(export_dir_text_, "form_factors");
        ImGui::SameLine();
        if (ImGui::Button("convergence")) saveViewPng(export_dir_text_, "convergence");
        if (ImGui::Button("Screenshot: lecture figure")) saveFigurePng((fs::path(export_dir_text_) / "figure.png").string());
    }
    ImGui::End();
}

void App::drawSceneWindow(Side& side, int index, ImVec2 pos, ImVec2 size) {
    beginFixedWindow(index == 0 ? "Scene view (A)" : "Scene view (B)", pos, size);
    if (index == 0) highlightIfPointedAt("scene");
    if (ImGui::Button("Reset camera")) side.view->resetCamera();
    ImGui::SameLine();
    const std::shared_ptr<const rad::Mesh> shown_mesh = shownMesh(side);
    if (side.picked >= 0 && shown_mesh && side.picked < long(shown_mesh->size())) {
        const rad::Mesh& mesh = *shown_mesh;
        const rad::Element& e = mesh.elements[std::size_t(side.picked)];
        const rad::Rgb b = side.shown && side.shown->radiosity.size() == mesh.size()
                               ? side.shown->radiosity[std::size_t(side.picked)]
                               : e.emission;
        ImGui::Text("element %ld (%s): B = (%.4g, %.4g, %.4g)", side.picked,
                    mesh.surfaces[std::size_t(e.surface)].name.c_str(), b.r, b.g, b.b);
    } else {
        ImGui::TextDisabled("drag: orbit, wheel: zoom, click: pick an element");
    }
    const ImVec2 avail = ImGui::GetContentRegionAvail();
    if (side.view->show(avail)) {
        const auto p = side.view->clickPosition();
        pickElement(side.view->pick(p[0], p[1]));
    }
    ImGui::End();
}

void App::drawFigureWindow(ImVec2 pos, ImVec2 size) {
    beginFixedWindow("Lecture figure: A (top) and B (bottom) at the stop iterations", pos, size,
                     ImGuiWindowFlags_NoScrollbar);
    if (ImGui::Button("Back to the scene views")) show_figure_ = false;
    ImGui::SameLine();
    if (ImGui::Button("Save figure PNG")) saveFigurePng((fs::path(export_dir_text_) / "figure.png").string());
    ImGui::SameLine();
    if (!compare_) ImGui::TextDisabled("turn compare mode on for the second row");
    else ImGui::TextDisabled("drag a tile: orbit all of them");
    figure_->draw(ImGui::GetContentRegionAvail());
    ImGui::End();
}

void App::saveFigurePng(const std::string& path) {
    try {
        std::error_code error;
        if (fs::path(path).has_parent_path()) fs::create_directories(fs::path(path).parent_path(), error);
        // Tiles of 4:3 at 480 px across, whatever the window's size: a figure for slides.
        writePng(path, figure_->compose(480, 360));
        info_message_ = "figure written to " + path;
        panel_message_.clear();
    } catch (const rad::UserError& e) {
        panel_message_ = e.what();
        script_error_ = e.what();
    }
}

void App::drawFormFactorWindow(ImVec2 pos, ImVec2 size) {
    beginFixedWindow("Form factors (A)", pos, size);
    highlightIfPointedAt("form_factors");
    ff_view_->draw(ImGui::GetContentRegionAvail(), *sides_[0].pipeline);
    ImGui::End();
}

void App::drawConvergenceWindow(ImVec2 pos, ImVec2 size) {
    beginFixedWindow("Convergence", pos, size);
    highlightIfPointedAt("convergence");
    bool time = convergence_->againstTime();
    if (ImGui::RadioButton("vs iteration", !time)) convergence_->setAgainstTime(false);
    ImGui::SameLine();
    if (ImGui::RadioButton("vs time", time)) convergence_->setAgainstTime(true);
    ImGui::SameLine();
    bool unshot = convergence_->showUnshot();
    if (ImGui::Checkbox("unshot power (dashed)", &unshot)) convergence_->setShowUnshot(unshot);
    // On the same line where it fits (a narrow window wraps it).
    const char* error_label = "true error (needs reference.json)";
    const float error_w = ImGui::GetFrameHeight() + ImGui::GetStyle().ItemInnerSpacing.x + ImGui::CalcTextSize(error_label).x;
    ImGui::SameLine();
    if (ImGui::GetContentRegionAvail().x < error_w) ImGui::NewLine();
    ImGui::BeginDisabled(!reference_.usable());
    bool error = show_error_ && reference_.usable();
    if (ImGui::Checkbox(error_label, &error)) show_error_ = error;
    ImGui::EndDisabled();
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
        ImGui::SetTooltip("%s", reference_.usable()
                                    ? "Each run's error against the scene's reference, one point per snapshot: worst "
                                      "surface (thick, darker) and mean probe (dashed, darker); the dotted line is "
                                      "twice the reference's noise. The residual falls on; the error stops at the "
                                      "discretisation's floor."
                                    : reference_.status.c_str());
    convergence_->show(ImGui::GetContentRegionAvail(), false);
    ImGui::End();
}

void App::drawFinalGatherWindow(ImVec2 pos, ImVec2 size) {
    beginFixedWindow("Final gather (A)", pos, size);
    if (ImGui::SmallButton("close")) show_gather_ = false;
    ImGui::SameLine();
    helpMarker("The shown solution displayed by final gathering (the display kernel final_gather): at the point "
               "each pixel sees, the emitters sampled with shadow rays plus the element solution gathered by "
               "hemisphere rays, from the scene view's camera. Rendered by rays on a worker thread, coarse to fine.");
    gather_->draw(ImGui::GetContentRegionAvail());
    ImGui::End();
}

void App::drawLessonChartWindow(ImVec2 pos, ImVec2 size) {
    beginFixedWindow("Lesson chart", pos, size, ImGuiWindowFlags_NoScrollbar);
    if (ImGui::SmallButton("close")) show_lesson_chart_ = false;
    ImGui::SameLine();
    helpMarker("The step's measured series, as `radiosity lesson` draws them in its report: they fill in once the "
               "step is measured (Run this step).");
    lesson_chart_rect_ = {0, 0, 0, 0};
    const std::size_t k = lessons_.shown();
    const rad::lessons::Step& step = lessons_.lesson().steps[k];
    const LessonPanel::Published published = lessons_.published();
    const ImVec2 slot = ImGui::GetContentRegionAvail();
    const int width = std::max(480, int(slot.x)), height = std::max(300, int(slot.y) - 4);
    const std::string key = std::to_string(k) + "/" + std::to_string(published.measured) + "/" +
                            rad::lessons::code(lessons_.language()) + "/" + std::to_string(width) + "x" + std::to_string(height);
    if (key != lesson_chart_key_) {  // new numbers, step, language or size: draw it again
        lesson_chart_key_ = key;
        lesson_chart_message_.clear();
        try {
            rad::fig::Chart chart = rad::lessons::measuredChart(step, published.values, lessons_.language());
            chart.width = width, chart.height = height;  // drawn at the slot's size: crisp text
            const rad::fig::Image image = rad::fig::renderChart(chart);
            lesson_chart_.upload(Image::fromRgb(image.width, image.height, image.rgb));
        } catch (const rad::UserError& e) {
            lesson_chart_message_ = published.measured > k ? e.what() : "the chart fills in once this step is measured (Run this step)";
            lesson_chart_.upload(Image{});
        }
    }
    if (!lesson_chart_message_.empty()) ImGui::TextDisabled("%s", lesson_chart_message_.c_str());
    if (lesson_chart_.id() != 0 && lesson_chart_.width() > 0) {
        const ImVec2 avail = ImGui::GetContentRegionAvail();
        const float scale = std::min(avail.x / float(lesson_chart_.width()), avail.y / float(lesson_chart_.height()));
        ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(lesson_chart_.id())),
                     ImVec2(lesson_chart_.width() * scale, lesson_chart_.height() * scale));
        const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
        lesson_chart_rect_ = {lo.x, lo.y, hi.x, hi.y};
    }
    highlightIfPointedAt("chart");
    ImGui::End();
}

void App::drawStudyWindow(ImVec2 pos, ImVec2 size) {
    beginFixedWindow("Study: worst surface error against time", pos, size, ImGuiWindowFlags_NoScrollbar);
    std::size_t failed = 0, plotted = 0;
    for (const StudyRun& r : study_.runs()) {
        failed += r.status != "ok";
        plotted += r.plotted;
    }
    ImGui::Text("%s: %zu of %zu runs plotted, %zu on the Pareto front",
                fs::path(study_.folder()).filename().string().c_str(), plotted, study_.runs().size(),
                study_.front().size());
    if (failed) {
        ImGui::SameLine();
        ImGui::TextDisabled("(%zu failed or timed out)", failed);
    }
    ImGui::SameLine();
    if (ImGui::SmallButton("close")) show_study_ = false;
    if (!study_message_.empty()) ImGui::TextDisabled("%s", study_message_.c_str());
    else ImGui::TextDisabled("hover: the configuration; click: run it in pipeline A");
    const long clicked = study_.draw(ImGui::GetContentRegionAvail(), study_loaded_run_);
    if (clicked >= 0) runStudyConfiguration(std::size_t(clicked));
    ImGui::End();
}

void App::drawScrubber(ImVec2 pos, ImVec2 size) {
    beginFixedWindow("Iteration", pos, size, ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoScrollbar);
    Side& a = sides_[0];
    ImGui::Checkbox("follow latest", &follow_latest_);
    ImGui::SameLine();
    if (compare_) {
        ImGui::Checkbox("link scrubbers", &link_scrubbers_);
        ImGui::SameLine();
    }
    for (long stop : a.pipeline->stopAt()) {
        ImGui::SameLine();
        const std::string label = "it " + std::to_string(stop);
        if (ImGui::SmallButton(label.c_str())) {
            follow_latest_ = false;
            for (int k = 0; k < int(a.history.size()); ++k)
                if (a.history[std::size_t(k)]->iteration <= stop) a.scrub = k;
            if (!link_scrubbers_ && compare_)
                for (int k = 0; k < int(sides_[1].history.size()); ++k)
                    if (sides_[1].history[std::size_t(k)]->iteration <= stop) sides_[1].scrub = k;
        }
    }
    auto slider = [&](Side& side, const char* id) {
        const int n = int(side.history.size());
        int index = std::clamp(side.scrub, 0, std::max(0, n - 1));
        char label[96];
        std::snprintf(label, sizeof label, "iteration %ld (snapshot %d of %d)",
                      n ? side.history[std::size_t(index)]->iteration : 0L, n ? index + 1 : 0, n);
        ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x * (compare_ && !link_scrubbers_ ? 0.45f : 0.9f));
        if (ImGui::SliderInt(id, &index, 0, std::max(0, n - 1), label)) {
            follow_latest_ = false;
            side.scrub = index;
        }
    };
    slider(a, "##scrubA");
    if (compare_ && !link_scrubbers_) {
        ImGui::SameLine();
        slider(sides_[1], "##scrubB");
    }
    ImGui::End();
}

// ---- Lessons --------------------------------------------------------------------------

float App::drawMenuBar() {
    float height = 0;
    if (!ImGui::BeginMainMenuBar()) return height;
    height = ImGui::GetWindowSize().y;
    const bool cs = lessons_.language() == rad::lessons::Language::cs;
    if (ImGui::BeginMenu(cs ? "Lekce###lessons" : "Lessons###lessons")) {
        if (ImFont* font = LessonPanel::textFont()) ImGui::PushFont(font);
        for (const LessonEntry& entry : lessons_.catalogue()) {
            char number[16];
            std::snprintf(number, sizeof number, "%02d  ", entry.number);
            const std::string label = number + entry.title.in(lessons_.language());
            const bool current = lessons_.isOpen() && lessons_.lesson().folder == entry.folder;
            if (ImGui::MenuItem(label.c_str(), nullptr, current, entry.error.empty() && !lessons_.busy()))
                openLesson(entry.folder.string());
            if (!entry.error.empty() && ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
                ImGui::SetTooltip("%s", entry.error.c_str());
        }
        ImGui::Separator();
        if (ImGui::MenuItem(cs ? "Zavřít lekci" : "Close the lesson", nullptr, false,
                            lessons_.isOpen() && !lessons_.busy()) &&
            lessons_.close())
            highlighted_.clear();
        if (LessonPanel::textFont()) ImGui::PopFont();
        ImGui::EndMenu();
    }
    if (ImGui::BeginMenu("Language / Jazyk###language")) {
        if (ImFont* font = LessonPanel::textFont()) ImGui::PushFont(font);
        if (ImGui::MenuItem("English", nullptr, !cs)) lessons_.setLanguage(rad::lessons::Language::en);
        if (ImGui::MenuItem(LessonPanel::textFont() ? "Čeština" : "Cestina", nullptr, cs))
            lessons_.setLanguage(rad::lessons::Language::cs);
        if (LessonPanel::textFont()) ImGui::PopFont();
        ImGui::EndMenu();
    }
    if (!lesson_message_.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", lesson_message_.c_str());
    ImGui::EndMainMenuBar();
    return height;
}

void App::openLesson(const std::string& path) {
    try {
        if (!lessons_.open(path)) return;  // a measurement runs
        lesson_scene_.clear();
        highlighted_.clear();
        lesson_message_.clear();
    } catch (const rad::UserError& e) {
        lesson_message_ = e.what();
    }
}

void App::highlightIfPointedAt(const char* view) {
    if (!lessons_.isOpen() || highlighted_ != view) return;
    // An orange frame inside the window's border, over everything.
    const ImVec2 p = ImGui::GetWindowPos(), s = ImGui::GetWindowSize();
    ImGui::GetForegroundDrawList()->AddRect(ImVec2(p.x + 2, p.y + 2), ImVec2(p.x + s.x - 2, p.y + s.y - 2),
                                            IM_COL32(245, 150, 0, 255), 0, 0, 5.0f);
    highlight_rect_ = {p.x, p.y, p.x + s.x, p.y + s.y};
}

void App::applyLessonStep(std::size_t k) {
    using rad::lessons::Action;
    const rad::lessons::Step& step = lessons_.lesson().steps[k];
    const LessonPipeline target = lessons_.pipelineAt(k);
    Side& a = sides_[0];
    lesson_message_.clear();
    try {
        setCompare(false);
        a.pipeline->pause();  // one restart, not one per stage
        a.pipeline->wait();
        bool changed = false, scene_changed = false;
        if (!target.scene.empty() && target.scene != lesson_scene_) {
            openScene(target.scene, false);
            if (!panel_message_.empty()) throw rad::UserError(panel_message_);
            lesson_scene_ = target.scene;
            changed = scene_changed = true;
        }
        // As the runner: a kernel the lesson has not set is the scene's, else the default; a
        // kernel whose SPEC is unchanged is kept (and with it the mesh and the form factors).
        auto choose = [&](const std::optional<std::string>& given, const std::optional<std::string>& from_scene,
                          const char* fallback) { return given ? *given : from_scene ? *from_scene : std::string(fallback); };
        const std::string where = lessons_.lesson().file.string();
        const std::string mesher =
            rad::chooseKernel<rad::Mesher>(choose(target.mesher, scene_->pipeline.mesher, kDefaultMesher), where).spec();
        const std::string form_factors = rad::chooseKernel<rad::FormFactorKernel>(
            choose(target.form_factors, scene_->pipeline.form_factors, kDefaultFormFactors), where).spec();
        const std::string solver =
            rad::chooseKernel<rad::Solver>(choose(target.solver, scene_->pipeline.solver, kDefaultSolver), where).spec();
        const PipelineSpec now = a.pipeline->spec();
        if (mesher != now.mesher) a.pipeline->setMesher(mesher), changed = true;
        if (form_factors != now.form_factors) a.pipeline->setFormFactors(form_factors), changed = true;
        if (solver != now.solver) a.pipeline->setSolver(solver), changed = true;
        const PipelineSpec spec = a.pipeline->spec();
        a.mesher.load(spec.mesher);
        a.form_factors.load(spec.form_factors);
        a.solver.load(spec.solver);

        // The actions: a reset restarts the solve; the last run / run until / step is what
        // pipeline A does (run until iteration K: a stop at K); a pick picks once the mesh is there.
        bool reset = false;
        const Action* solve = nullptr;
        std::vector<const Action*> edits;  // live edits of the solve (edit_panel.h)
        for (const Action& action : step.actions) {
            if (action.kind == Action::Kind::reset) reset = true, solve = nullptr;
            else if (action.kind == Action::Kind::pick) options_.pick = action.element, pick_applied_ = false;
            else if (action.kind == Action::Kind::edit) edits.push_back(&action);
            else solve = &action;
        }
        // New elements (another scene, mesher or solver) and no pick of their own: the element
        // picked at an earlier step is not theirs (lesson 15: a leaf of the hierarchy, then a
        // uniform mesh), so nothing stays picked.
        const bool picks = std::any_of(step.actions.begin(), step.actions.end(),
                                       [](const Action& action) { return action.kind == Action::Kind::pick; });
        if (changed && !picks && (scene_changed || mesher != now.mesher || solver != now.solver)) {
            a.picked = -1;
            options_.pick = -1;
            pick_applied_ = false;
        }
        if (reset) a.pipeline->reset();
        for (const Action* edit : edits) {
            try {
                applyScriptedEdit(*a.pipeline, {edit->surface, edit->emission, edit->reflectance, edit->move});
            } catch (const rad::UserError& e) {
                panel_message_ = e.what();
            }
        }
        std::vector<long> stops = options_.stop_at;
        if (solve && solve->kind == Action::Kind::run_until && solve->iteration >= 0) stops = {solve->iteration};
        a.pipeline->setStopAt(stops);
        follow_latest_ = true;
        if (solve && solve->kind == Action::Kind::step) a.pipeline->step(solve->count);
        else if (solve) a.pipeline->run();
        else if (changed || reset || !a.pipeline->mesh()) a.pipeline->computeAllFormFactors();  // mesh and F, B = B_e

        // What to show.
        const rad::lessons::Show& show = step.show;
        // A step that names views of the sandbox shows those only; one that names none (or only
        // the headless chart, whose numbers are the panel's) leaves the views as they are.
        auto named = [&](const char* view) { return std::find(show.views.begin(), show.views.end(), view) != show.views.end(); };
        if (named("scene") || named("form_factors") || named("convergence")) {
            show_scene_ = named("scene");
            show_ff_ = named("form_factors");
            show_convergence_ = named("convergence");
            show_figure_ = false;
            if (show_ff_) show_study_ = false;
        } else if (scene_changed) {
            show_scene_ = show_convergence_ = true;  // a new scene: show it and its solve
            show_figure_ = false;
        }
        highlighted_ = !show.point_at.empty() ? show.point_at : show.views.size() == 1 ? show.views.front() : "";
        display_.colouring = show.colouring == "unshot"         ? Colouring::Unshot
                             : show.colouring == "form_factors" ? Colouring::FormFactorRow
                                                                : Colouring::Radiosity;
        display_.edges = show.colouring == "elements";  // the elements: their edges drawn
        display_.smooth = show.display == "smooth";
        // A display kernel's SPEC (not flat or smooth): the final-gather view renders it beside
        // the scene, as the step's images show it; otherwise that view closes.
        const bool kernel_display = show.display != "flat" && show.display != "smooth";
        show_gather_ = kernel_display;
        display_.display_kernel = kernel_display ? show.display : "final_gather";
        if (show.camera) sides_[0].view->setSceneCamera(show.camera);  // the step's camera (linked: B's too)
        show_lesson_chart_ = show.chart.has_value();
        lesson_chart_key_.clear();
        if (show.exposure > 0) display_.exposure = show.exposure;
    } catch (const rad::UserError& e) {
        lesson_message_ = e.what();
    }
}

void App::runLessonStep() {
    if (!lessons_.isOpen() || lessons_.busy()) return;
    applyLessonStep(lessons_.shown());
    lessons_.measureUpTo(lessons_.shown());
}

void App::lessonWalk() {
    if (!walk_waiting_) {
        lessons_.show(std::size_t(walk_next_));
        runLessonStep();
        walk_waiting_ = true;
        walk_frames_ = 0;
        return;
    }
    if (lessons_.busy() || sides_[0].pipeline->status().running) {
        walk_frames_ = 0;
        return;
    }
    if (++walk_frames_ < 3) return;  // the panel drawn with the step's narration and numbers
    WalkRecord record;
    record.step = lessons_.drawnStep() + 1;
    record.narration = lessons_.drawnNarration();
    for (const auto& [name, value] : lessons_.published().values) record.measured.push_back(name);
    walk_.push_back(std::move(record));
    walk_waiting_ = false;
    if (walk_next_ + 1 >= options_.lesson_step) walk_next_ = -1;  // done: scripted mode goes on
    else ++walk_next_;
}

// ---- Actions --------------------------------------------------------------------------

void App::openScene(const std::string& path, bool run) {
    try {
        auto scene = std::make_shared<rad::Scene>(rad::loadScene(path));
        scene_ = scene;
        scene_path_text_ = path;
        panel_message_.clear();
        for (Side& side : sides_) {
            if (!side.pipeline) continue;
            side.pipeline->setScene(scene_);
            if (side.view) side.view->forgetMesh();  // the old driver, and its mesh, are gone
            side.picked = -1;
            side.exposure_set = false;
            side.history.clear();
            side.shown.reset();
            if (run) side.pipeline->run();
        }
        if (ff_view_) ff_view_->scene().forgetMesh();
        options_.exposure.reset();
        options_.reference.clear();  // --reference named the first scene's
        loadReference();
        sides_[0].view->setSceneCamera(scene_->camera);
        glfwSetWindowTitle(window_, ("radiosity sandbox - " + scene_->name).c_str());
    } catch (const rad::UserError& e) {
        panel_message_ = e.what();
    }
}

void App::setCompare(bool on) {
    if (on == compare_) return;
    compare_ = on;
    Side& b = sides_[1];
    if (on && !b.pipeline) {
        b.pipeline = std::make_unique<Pipeline>("B", scene_, sides_[0].pipeline->spec());
        b.pipeline->setStopAt(sides_[0].pipeline->stopAt());
        const PipelineSpec s = b.pipeline->spec();
        b.mesher.load(s.mesher);
        b.form_factors.load(s.form_factors);
        b.solver.load(s.solver);
        b.picked = sides_[0].picked;
        b.pipeline->run();
    }
    sides_[0].runs_version = -1;
}

void App::saveViewPng(const std::string& dir, const std::string& name) {
    try {
        std::error_code error;
        fs::create_directories(dir, error);
        Image image;
        if (name == "scene") image = sides_[0].view->capture();
        else if (name == "scene_b" && compare_) image = sides_[1].view->capture();
        else if (name == "form_factors") image = ff_view_->scene().capture();
        else if (name == "convergence") image = convergence_->capture();
        else if (name == "form_factor_matrix") image = ff_view_->heatMap().image();
        else if (name == "hemicube") image = ff_view_->hemicube().image();
        if (image.width > 0) writePng((fs::path(dir) / (name + ".png")).string(), image);
        panel_message_.clear();
    } catch (const rad::UserError& e) {
        panel_message_ = e.what();
    }
}

void App::exportAll(const std::string& dir) {
    try {
        std::error_code error;
        fs::create_directories(dir, error);
        if (error) throw rad::UserError(dir + ": cannot create the export folder (" + error.message() + ")");
        for (int k = 0; k < (compare_ ? 2 : 1); ++k) {
            Side& side = sides_[std::size_t(k)];
            if (!side.pipeline->mesh()) continue;
            const fs::path out = k == 0 ? fs::path(dir) : fs::path(dir) / "compare_b";
            fs::create_directories(out / "snapshots", error);
            const auto history = side.pipeline->history();
            // PNGs: the stop iterations if there are any, else up to 64 evenly spaced snapshots.
            std::vector<bool> png(history.size(), false);
            const auto& stops = side.pipeline->stopAt();
            if (!stops.empty()) {
                for (std::size_t i = 0; i < history.size(); ++i)
                    png[i] = std::find(stops.begin(), stops.end(), history[i]->iteration) != stops.end();
            } else {
                const std::size_t stride = std::max<std::size_t>(1, history.size() / 64);
                for (std::size_t i = 0; i < history.size(); i += stride) png[i] = true;
            }
            if (!history.empty()) png.back() = true;
            std::vector<std::pair<double, std::string>> series;
            const auto shown = side.shown;
            for (std::size_t i = 0; i < history.size(); ++i) {
                const auto& snap = history[i];
                // Each snapshot with its own mesh (a refining mesher's run has several).
                const std::shared_ptr<const rad::Mesh> mesh = snap->mesh ? snap->mesh : side.pipeline->mesh();
                if (snap->radiosity.size() != mesh->size()) continue;
                char name[64];
                std::snprintf(name, sizeof name, "snapshots/iteration_%06ld", snap->iteration);
                rad::writeVtp(out / (std::string(name) + ".vtp"), *mesh, *snap);
                series.emplace_back(double(snap->iteration), std::string(name) + ".vtp");
                if (png[i]) {
                    side.view->setMesh(mesh, side.pipeline->status().mesh_generation);
                    side.view->setSnapshot(snap);
                    side.view->setCaption(side.pipeline->label() + ": " + side.pipeline->spec().solver +
                                          "   iteration " + std::to_string(snap->iteration));
                    writePng((out / (std::string(name) + ".png")).string(), side.view->capture());
                }
            }
            const std::shared_ptr<const rad::Mesh> mesh = shownMesh(side);
            side.view->setMesh(mesh, side.pipeline->status().mesh_generation);
            side.view->setSnapshot(shown);
            side.view->markDirty();
            rad::writePvd(out / "snapshots.pvd", series);
            const auto runs = side.pipeline->runs();
            rad::writeConvergenceCsv(out / "convergence.csv",
                                     runs.empty() ? std::vector<rad::ConvergenceRecord>{} : runs.back().records);
            if (shown && shown->radiosity.size() == mesh->size()) {
                rad::writeElementsCsv(out / "elements.csv", *mesh, shown->radiosity);
                rad::writeVtp(out / "solution.vtp", *mesh, *shown);
            }
            writePng((out / (k == 0 ? "scene.png" : "scene_b.png")).string(), side.view->capture());
        }
        if (formFactorsShown()) saveViewPng(dir, "form_factors");
        if (formFactorsShown() && ff_view_->heatMapReady()) saveViewPng(dir, "form_factor_matrix");
        if (formFactorsShown() && ff_view_->hemicubeReady()) saveViewPng(dir, "hemicube");
        if (show_convergence_) saveViewPng(dir, "convergence");
        if (show_figure_) saveFigurePng((fs::path(dir) / "figure.png").string());
        panel_message_.clear();
        info_message_ = "exported to " + dir;
    } catch (const rad::UserError& e) {
        panel_message_ = e.what();
        script_error_ = e.what();
    }
}

// ---- Scripted mode --------------------------------------------------------------------

void App::writeState(const std::string& path) {
    nlohmann::json state;
    int w = 0, h = 0;
    glfwGetFramebufferSize(window_, &w, &h);
    state["window"] = {w, h};
    state["compare"] = compare_;
    state["font_scale"] = font_scale_;
    nlohmann::json views = nlohmann::json::object();
    if (show_scene_ && !show_figure_) views["scene"] = rectJson(sides_[0].view->rect());
    if (show_scene_ && !show_figure_ && compare_) views["scene_b"] = rectJson(sides_[1].view->rect());
    if (show_figure_) {
        // Every tile is a view ("figure_A_24": pipeline A at iteration 24) and is listed
        // with the iteration it shows.
        nlohmann::json tiles = nlohmann::json::array();
        for (int r = 0; r < FigureView::kRows; ++r) {
            if (!figure_->rowUsed(r)) continue;
            for (int c = 0; c < figure_->columns(); ++c) {
                const std::string name = std::string("figure_") + (r == 0 ? "A" : "B") + "_" +
                                         std::to_string(figure_->iterations()[std::size_t(c)]);
                views[name] = rectJson(figure_->tile(r, c).rect());
                tiles.push_back({{"view", name},
                                 {"row", r},
                                 {"iteration", figure_->iterations()[std::size_t(c)]},
                                 {"shown_iteration", figure_->shownIteration(r, c)},
                                 {"solver", sides_[std::size_t(r)].pipeline->spec().solver}});
            }
        }
        state["figure"] = tiles;
    }
    if (formFactorsShown()) {
        views["form_factor_scene"] = rectJson(ff_view_->scene().rect());
        if (ff_view_->heatMapReady()) views["form_factor_matrix"] = rectJson(ff_view_->heatMapRect());
        if (ff_view_->hemicubeReady()) views["hemicube"] = rectJson(ff_view_->hemicubeRect());
    }
    if (show_convergence_) views["convergence"] = rectJson(convergence_->rect());
    if (gatherShown() && gather_->ready()) views["final_gather"] = rectJson(gather_->rect());
    if (lessonChartShown() && lesson_chart_rect_[2] > lesson_chart_rect_[0]) views["lesson_chart"] = rectJson(lesson_chart_rect_);
    if (show_study_ && study_.loaded()) views["study"] = rectJson(study_.rect());
    state["views"] = views;
    state["display"] = {{"exposure", display_.exposure},
                        {"gamma", display_.gamma},
                        {"tone_map", display_.tone_map == ToneMap::Clamp ? "clamp" : "reinhard"},
                        {"colouring", kColouringNames[int(display_.colouring)]},
                        {"smooth", display_.smooth},
                        {"final_gather_view", gatherShown() ? display_.display_kernel : std::string()}};
    nlohmann::json pipelines = nlohmann::json::array();
    for (int k = 0; k < (compare_ ? 2 : 1); ++k) {
        Side& side = sides_[std::size_t(k)];
        const PipelineStatus s = side.pipeline->status();
        const PipelineSpec spec = side.pipeline->spec();
        nlohmann::json p = {{"label", side.pipeline->label()},
                            {"mesher", spec.mesher},
                            {"form_factors", spec.form_factors},
                            {"solver", spec.solver},
                            {"elements", s.elements},
                            {"iteration", s.iteration},
                            {"shown_iteration", side.shown ? side.shown->iteration : -1},
                            {"snapshots", side.history.size()},
                            {"residual", s.residual},
                            {"finished", s.finished},
                            {"converged", s.summary.converged},
                            {"solves", s.solves},
                            {"mesh_generation", s.mesh_generation},
                            {"form_factor_generation", s.ff_generation},
                            {"times_s", {{"mesh", s.times.mesh_s}, {"form_factors", s.times.form_factors_s}, {"solve", s.times.solve_s}}},
                            {"picked", side.picked},
                            {"error", s.error},
                            {"runs", side.pipeline->runs().size()}};
        if (const FormFactorLease f = side.pipeline->formFactors()) p["form_factor_rows"] = f->rowsComputed();
        // The mesh of the snapshot shown (the scene view draws it), and the refinements of the solve.
        const std::shared_ptr<const rad::Mesh> shown_mesh = shownMesh(side);
        p["shown_elements"] = shown_mesh ? shown_mesh->size() : 0;
        p["shown_boundaries"] = shown_mesh ? shown_mesh->boundaries.size() : 0;
        p["scene_view_elements"] = side.view->mesh() ? side.view->mesh()->size() : 0;
        if (shown_mesh && side.picked >= 0 && side.picked < long(shown_mesh->size()))
            p["picked_surface"] = shown_mesh->surfaces[std::size_t(shown_mesh->elements[std::size_t(side.picked)].surface)].name;
        if (const auto* entry = rad::registry<rad::Solver>().find(spec.solver.substr(0, spec.solver.find(':'))))
            p["solver_summary"] = entry->summary;
        p["solver_statistics"] = s.solver_statistics;
        p["links"] = side.links.state();  // the picked element's links (links_panel.h)
        p["links"]["drawn"] = side.view->linksShown();
        nlohmann::json refinements = nlohmann::json::array();
        const auto runs = side.pipeline->runs();
        if (!runs.empty())
            for (const rad::RefinementRecord& r : runs.back().refinements)
                refinements.push_back({{"iteration", r.iteration},
                                       {"elements_before", r.elements_before},
                                       {"elements_after", r.elements_after}});
        p["refinements"] = refinements;
        // The true error of the shown snapshot, and how many snapshots of this solve have a point.
        nlohmann::json accuracy = {{"message", side.accuracy.message()}};
        if (const rad::ErrorReport* r = side.accuracy.reportFor(shown_mesh.get(), side.shown)) {
            std::size_t with_probe = 0;
            for (double e : r->element_probe_error) with_probe += std::isfinite(e);
            accuracy.update({{"surface_max", r->surface_max},
                             {"worst_surface", r->worst_surface},
                             {"surface_mean", r->surface_mean},
                             {"probe_smooth_l1", r->probe_smooth_l1},
                             {"probe_flat_l1", r->probe_flat_l1},
                             {"noise_surface_max", r->noise_surface_max},
                             {"noise_probe_l1", r->noise_probe_l1},
                             {"surface_max_at_noise", r->surfaceMaxAtNoise()},
                             {"elements_with_probe", with_probe},
                             {"summary", r->summaryLine()}});
        }
        const auto& curves = side.accuracy.curves();
        const auto curve = curves.find(side.history_solve);
        accuracy["curve_points"] = curve == curves.end() ? 0 : curve->second.size();
        p["accuracy"] = accuracy;
        pipelines.push_back(p);
    }
    state["pipelines"] = pipelines;
    if (plugin_watch_) state["plugin_watch"] = plugin_watch_->state();
    state["reference"] = {{"path", reference_.path.string()},
                          {"usable", reference_.usable()},
                          {"status", reference_.status}};
    {
        // The chart's colours of pipeline A's current run (its residual, its error curves).
        const std::size_t runs_a = sides_[0].pipeline->runs().size();
        const std::size_t run = runs_a ? runs_a - 1 : 0;
        const auto residual = chartColour(run), error = errorColour(run);
        state["convergence_chart"] = {{"true_error_shown", show_error_ && reference_.usable()},
                                      {"error_curves", convergence_->errorCurvesDrawn()},
                                      {"noise_level", std::isfinite(sides_[0].accuracy.noiseLevel())
                                                          ? nlohmann::json(sides_[0].accuracy.noiseLevel())
                                                          : nlohmann::json()},
                                      {"residual_colour", {residual[0], residual[1], residual[2]}},
                                      {"error_colour", {error[0], error[1], error[2]}}};
    }
    if (study_.loaded()) {
        nlohmann::json points = nlohmann::json::array();
        if (show_study_)
            for (const auto& d : study_.drawnPoints())
                points.push_back({{"run", d.run}, {"x", d.x}, {"y", d.y}, {"colour", {d.colour[0], d.colour[1], d.colour[2]}}});
        std::size_t plotted = 0;
        for (const StudyRun& r : study_.runs()) plotted += r.plotted;
        state["study"] = {{"folder", study_.folder()},
                          {"shown", show_study_},
                          {"runs", study_.runs().size()},
                          {"plotted", plotted},
                          {"methods", study_.methods()},
                          {"front", study_.front()},
                          {"loaded_run", study_loaded_run_},
                          {"points", points}};
    }
    const FormFactorStats& ff = ff_view_->stats();
    state["form_factor_view"] = {{"element", ff.element},
                                 {"row_sum", ff.row_sum},
                                 {"reciprocity_error", ff.reciprocity_error},
                                 {"rows_computed", ff.rows_computed}};
    // Visible elements of scene view A: window pixel positions of their centroids.
    nlohmann::json probes = nlohmann::json::array();
    if (show_scene_ && !show_figure_) {
        const Rect& r = sides_[0].view->rect();
        for (const auto& probe : sides_[0].view->probes(4000))
            probes.push_back({probe.id, r[0] + probe.x, r[3] - probe.y});
    }
    state["probes"] = probes;
    if (lessons_.isOpen()) {
        const auto& lesson = lessons_.lesson();
        const LessonPanel::Published p = lessons_.published();
        nlohmann::json values = nlohmann::json::object();
        for (const auto& [name, value] : p.values)
            values[name] = value.series ? nlohmann::json(value.numbers)
                                        : nlohmann::json(value.numbers.empty() ? 0.0 : value.numbers.front());
        nlohmann::json walk = nlohmann::json::array();
        for (const WalkRecord& r : walk_) walk.push_back({{"step", r.step}, {"narration", r.narration}, {"measured", r.measured}});
        state["views"]["lesson_panel"] = rectJson(lessons_.rect());
        state["lesson"] = {{"id", lesson.slug},
                           {"title", lesson.title.in(lessons_.language())},
                           {"language", rad::lessons::code(lessons_.language())},
                           {"steps", lesson.steps.size()},
                           {"step", lessons_.drawnStep() + 1},
                           {"narration", lessons_.drawnNarration()},
                           {"measured_steps", p.measured},
                           {"busy", lessons_.busy()},
                           {"values", values},
                           {"claim", {{"checked", p.claim_checked}, {"held", p.held}, {"explanation", p.explanation}}},
                           {"error", p.error.empty() ? lesson_message_ : p.error},
                           {"highlighted", highlighted_},
                           {"highlight_rect", rectJson(highlight_rect_)},
                           {"walk", walk}};
    }
    std::ofstream out(path);
    out << state.dump(1) << '\n';
    if (!out) throw rad::UserError(path + ": cannot write");
}

bool App::scriptStep() {
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_time_).count();
    if (elapsed > options_.timeout_s) {
        script_error_ = "timed out after " + std::to_string(int(options_.timeout_s)) + " s (--timeout)";
        return true;
    }
    if (walk_next_ >= 0) return false;  // --lesson-step: the walk first (lessonWalk)
    bool idle = true;
    for (int k = 0; k < (compare_ ? 2 : 1); ++k) idle = idle && !sides_[std::size_t(k)].pipeline->status().running;

    if (options_.benchmark_fps) {
        // Baseline first: frames with nothing running (after the first ones compiled the
        // shaders); then measure while the solver runs, from the first frame in its solve stage.
        if (!bench_baseline_done_) {
            if (frame_count_ == 10) {
                bench_measuring_ = true;
                bench_start_ = Clock::now();
                bench_frame_s_.clear();
                bench_renders_start_ = sides_[0].view->renders();
            } else if (bench_measuring_ && long(bench_frame_s_.size()) >= 60) {
                bench_measuring_ = false;
                bench_baseline_done_ = true;
                bench_baseline_fps_ =
                    double(bench_frame_s_.size()) / std::chrono::duration<double>(Clock::now() - bench_start_).count();
                sides_[0].pipeline->run();
            }
            return false;
        }
        const PipelineStatus s = sides_[0].pipeline->status();
        if (!bench_measuring_ && s.running && s.stage == "solve" && frame_count_ > 5) {
            bench_measuring_ = true;
            bench_start_ = Clock::now();
            bench_start_iteration_ = s.iteration;
            bench_frame_s_.clear();
            bench_renders_start_ = sides_[0].view->renders();
            bench_renders_ = {sides_[0].view->renders(), ff_view_->scene().renders(), convergence_->renders()};
        }
        if (bench_measuring_ && (long(bench_frame_s_.size()) >= options_.frames || idle)) {
            const double seconds = std::chrono::duration<double>(Clock::now() - bench_start_).count();
            std::vector<double> sorted = bench_frame_s_;
            std::sort(sorted.begin(), sorted.end());
            const double median = sorted.empty() ? 0 : sorted[sorted.size() / 2];
            const double fps = seconds > 0 ? double(bench_frame_s_.size()) / seconds : 0;
            const double ratio = bench_baseline_fps_ > 0 ? fps / bench_baseline_fps_ : 0.0;
            const PipelineStatus end = sides_[0].pipeline->status();
            int w = 0, h = 0;
            glfwGetFramebufferSize(window_, &w, &h);
            bench_failed_ = fps < 30;
            // The one line (stdout), then what it was measured on (stderr).
            std::printf("fps while solving: %.1f (target 30), idle: %.1f, ratio to idle: %.2f\n", fps,
                        bench_baseline_fps_, ratio);
            std::fflush(stdout);
            std::fprintf(stderr,
                         "benchmark-fps: %s; %zu elements, window %dx%d, %zu frames in %.2f s (median frame %.1f ms) "
                         "while the solver ran %ld iterations%s; re-renders while solving: scene view %ld (last %.1f "
                         "ms), form-factor view %ld, convergence view %ld (views render only when their content "
                         "changes: snapshots at most %.0f/s, the chart at most 4/s)\n",
                         bench_failed_ ? "FAIL (below 30 fps)" : "pass", end.elements, w, h, bench_frame_s_.size(),
                         seconds, 1000 * median, end.iteration - bench_start_iteration_,
                         end.running ? "" : " (it finished during the measurement)",
                         sides_[0].view->renders() - bench_renders_start_, 1000 * sides_[0].view->lastRenderSeconds(),
                         bench_renders_.size() > 1 ? ff_view_->scene().renders() - bench_renders_[1] : 0L,
                         bench_renders_.size() > 2 ? convergence_->renders() - bench_renders_[2] : 0L,
                         live_updates_per_second_);
            return true;
        }
        if (idle && !bench_measuring_) {
            script_error_ = "the solver stopped before the measurement began";
            return true;
        }
        return false;
    }

    switch (phase_) {
    case Phase::Solving:
        if (!idle || frame_count_ < 2) return false;
        if (!switched_ && (!options_.switch_solver.empty() || !options_.switch_form_factors.empty())) {
            switched_ = true;
            Side& a = sides_[0];
            if (!options_.switch_form_factors.empty()) {
                a.pipeline->setFormFactors(options_.switch_form_factors);
                a.form_factors.load(a.pipeline->spec().form_factors);
            }
            if (!options_.switch_solver.empty()) {
                a.pipeline->setSolver(options_.switch_solver);
                a.solver.load(a.pipeline->spec().solver);
            }
            a.pipeline->run();
            return false;
        }
        if (then_edited_ < options_.then_edit.size()) {
            // The next live edit: made on the converged solve, which then reconverges (edit_panel.h).
            const ScriptedEdit edit = parseScriptedEdit(options_.then_edit[then_edited_++]);
            applyScriptedEdit(*sides_[0].pipeline, edit);
            edit_panel_.select(edit.surface);
            std::fprintf(stderr, "--then-edit %s: %s\n", options_.then_edit[then_edited_ - 1].c_str(),
                         rad::continuationName(sides_[0].pipeline->lastEdit().how));
            return false;
        }
        if (then_edited_ > 0 && then_edited_ == options_.then_edit.size()) {
            std::fprintf(stderr, "--then-edit: %s\n", editTimingText(sides_[0].pipeline->lastEdit()).c_str());
            ++then_edited_;  // reported once
        }
        if (plugin_watch_ && plugin_watch_->reloads() < options_.wait_for_reload) {
            // --wait-for-reload: the test changes a plug-in's file now; its reload restarts the solve.
            if (!reload_wait_said_)
                std::fprintf(stderr, "radiosity-sandbox: waiting for %ld plug-in reloads in %s\n",
                             options_.wait_for_reload, plugin_watch_->folder().c_str());
            reload_wait_said_ = true;
            return false;
        }
        phase_ = Phase::Settling;
        settle_frames_ = 0;
        if (options_.scrub_to >= 0) scrubTo(options_.scrub_to);
        return false;
    case Phase::Settling:
        // The error curves are measured a few snapshots a frame: wait for them to be complete.
        for (int k = 0; k < (compare_ ? 2 : 1); ++k)
            if (!sides_[std::size_t(k)].accuracy_done) return false;
        if (gatherShown() && sides_[0].shown && !gather_->complete()) return false;  // every level rendered
        if (++settle_frames_ < std::max(1L, options_.frames)) return false;
        if (!options_.export_dir.empty() && then_scrubbed_ == 0) exportAll(options_.export_dir);
        phase_ = Phase::Finishing;
        screenshot_now_ = true;  // the next frame is captured (views re-rendered after the export)
        return false;
    case Phase::Finishing:
        if (then_scrubbed_ < options_.then_scrub_to.size()) {
            // The next --then-scrub-to iteration: scrubbed to, settled, captured.
            scrubTo(options_.then_scrub_to[then_scrubbed_++]);
            phase_ = Phase::Settling;
            settle_frames_ = 0;
            return false;
        }
        phase_ = Phase::Done;
        return true;
    case Phase::Done:
        return true;
    }
    return true;
}

void App::scrubTo(long iteration) {
    // As the scrubber would: follow latest off, A's index at the iteration (B linked); the
    // last snapshot at or before it (iteration < 0: the newest).
    follow_latest_ = false;
    const auto history = sides_[0].pipeline->history();
    if (iteration < 0) {
        sides_[0].scrub = int(history.size()) - 1;
        return;
    }
    for (int k = 0; k < int(history.size()); ++k)
        if (history[std::size_t(k)]->iteration <= iteration) sides_[0].scrub = k;
}

int App::exitStatus() const {
    if (!script_error_.empty()) {
        std::fprintf(stderr, "radiosity-sandbox: %s\n", script_error_.c_str());
        return 2;
    }
    if (!options_.scripted()) return 0;
    if (options_.benchmark_fps && bench_failed_) return 1;  // below the target frame rate
    if (lessons_.isOpen()) {
        // A lesson whose measurement failed (a scene without its reference, a solve that did not
        // reach an iteration it shows) is the lesson file's to fix.
        const std::string error = lessons_.published().error;
        if (!error.empty() || !lesson_message_.empty()) {
            std::fprintf(stderr, "radiosity-sandbox: %s\n", (error.empty() ? lesson_message_ : error).c_str());
            return 2;
        }
    }
    for (int k = 0; k < (compare_ ? 2 : 1); ++k) {
        const PipelineStatus s = sides_[std::size_t(k)].pipeline->status();
        if (s.error.empty()) continue;
        std::fprintf(stderr, "radiosity-sandbox: %s\n", s.error.c_str());
        return s.error.rfind("numerical failure", 0) == 0 ? 3 : s.error.rfind("internal", 0) == 0 ? 4 : 2;
    }
    return 0;
}

}  // namespace sandbox
