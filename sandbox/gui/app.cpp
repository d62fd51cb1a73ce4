// The sandbox application: construction, the window and its frame loop, polling the
// pipelines and plug-ins, picking, and opening a scene. The panels are drawn in
// app_panels.cpp, the true error and the study plot in app_accuracy.cpp, lessons in
// app_lessons.cpp, export in app_export.cpp, scripted mode in app_script.cpp.
#include "app.h"

#include <dlfcn.h>

#include <GL/glew.h>
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <vtkCamera.h>

#include "app_internal.h"
#include "core/geometry.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;

namespace sandbox {

using namespace app_detail;

App::App(Options options) : options_(std::move(options)) {
    // The watched plug-ins first: --solver may name one of their kernels.
    if (!options_.plugin_dir.empty()) plugin_watch_ = std::make_unique<PluginWatch>(options_.plugin_dir);
    if (options_.benchmark_fps) {
        // Without a scene: ~4000 elements of the Cornell box; shooting, so rows are computed as they
        // are shot. A scene of the user's keeps its own kernels (its file's, else the defaults).
        const bool cornell = options_.scene.empty();
        if (cornell) options_.scene = defaultScenePath();
        if (cornell && options_.mesher.empty()) options_.mesher = "uniform:max_edge=0.0275";  // 4021 elements
        if (options_.solver.empty()) options_.solver = "southwell:tolerance=0";
        if (cornell && options_.form_factors.empty()) options_.form_factors = "exact";  // as measured since session 1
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
    if (options_.compare_with_reference) {
        // Pipeline B: A with its plug-in's kernels replaced by the reference (compare_reference.h).
        sides_[0].reference = referenceKernels(a, options_.compare_reference, *scene_, "--compare-reference");
        sides_[1].pipeline = std::make_unique<Pipeline>("B", scene_, withReference(a, sides_[0].reference));
        sides_[1].pipeline->setStopAt(options_.stop_at);
        compare_ = true;
    } else if (options_.compare) {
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
                             "reflectance, form-factor, error, error estimate, difference");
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
        // Waiting for a plug-in's rebuild (--wait-for-reload): two frames a second, asleep in
        // between (the watch looks at the folder once a second), so that the compiler has the cores.
        if (waiting_for_reload_) glfwWaitEventsTimeout(0.5);
        else glfwPollEvents();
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
        if (first_scene_frame_s_ < 0 && sides_[0].view->mesh()) {
            // The first frame that shows the scene: how long it took, and on request its picture.
            first_scene_frame_s_ = std::chrono::duration<double>(Clock::now() - created_).count();
            if (!options_.first_scene_screenshot.empty()) writeShot(options_.first_scene_screenshot, w, h);
        }
        if (screenshot_now_ && !options_.screenshot.empty()) {
            screenshot_now_ = false;
            // --then-scrub-to's shots beside the first: FILE_1.png, FILE_2.png, ...
            fs::path shot = options_.screenshot;
            if (then_scrubbed_ > 0)
                shot = shot.parent_path() /
                       (shot.stem().string() + "_" + std::to_string(then_scrubbed_) + shot.extension().string());
            writeShot(shot, w, h);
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

void App::writeShot(const fs::path& shot, int w, int h) {
    glFinish();
    try {
        std::error_code ignored;
        if (shot.has_parent_path()) fs::create_directories(shot.parent_path(), ignored);
        writePng(shot.string(), readWindow(w, h));
        writeState(fs::path(shot).replace_extension(".json").string());
    } catch (const rad::UserError& e) {
        script_error_ = e.what();
    }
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
            if (!uses[k]) continue;
            resume[k] = sides_[k].pipeline->cancelForReload();
            sides_[k].charted_from = sides_[k].pipeline->runs().size();  // the worker is stopped: no run comes in between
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
    // At most live_updates_per_second_, and fewer where a redraw of the scene view is slow (Lucy's
    // box: 13-65 ms): redraws take at most a quarter of the time, so the frame rate holds.
    const double render_s = sides_[0].view ? sides_[0].view->lastRenderSeconds() : 0.0;
    const double live_rate = std::clamp(0.25 / std::max(render_s, 1e-4), 2.0, live_updates_per_second_);
    const bool live_due = now - last_live_update_ > std::chrono::duration<double>(1.0 / live_rate);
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
    updateDifference();
    for (int k = 0; k < (compare_ ? 2 : 1); ++k) {
        Side& side = sides_[std::size_t(k)];
        side.view->setDifference(difference_.available ? difference_.per_element : std::vector<double>{});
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
                             long(a.charted_from) * 65537 + (compare_ ? long(sides_[1].charted_from) * 257 : 0) +
                             a.accuracy.version() * 7919 + (compare_ ? sides_[1].accuracy.version() * 104729 : 0) +
                             long(difference_series_.size()) * 31 + (compare_ ? 17 : 0);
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
            // The runs before a plug-in's reload are left out: B's first, then A's (indices shift).
            const std::size_t hide_a = std::min(a.charted_from, runs_a);
            const std::size_t hide_b = compare_ ? std::min(sides_[1].charted_from, runs.size() - runs_a) : 0;
            runs.erase(runs.begin() + long(runs_a), runs.begin() + long(runs_a + hide_b));
            errors.erase(errors.begin() + long(runs_a), errors.begin() + long(runs_a + hide_b));
            runs.erase(runs.begin(), runs.begin() + long(hide_a));
            errors.erase(errors.begin(), errors.begin() + long(hide_a));
            convergence_->setRuns(runs);
            convergence_->setErrors(std::move(errors), noise);
            convergence_->setDifference(compare_ ? difference_series_ : std::vector<DifferencePoint>{});
            convergence_->setMarker(current_a >= hide_a ? current_a - hide_a : 0, a.shown ? a.shown->iteration : -1);
        } else if (!running) {
            const std::size_t runs_a = a.pipeline->runs().size(), hide_a = std::min(a.charted_from, runs_a);
            convergence_->setMarker(runs_a > hide_a ? runs_a - hide_a - 1 : 0, a.shown ? a.shown->iteration : -1);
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
            side.reference = {};  // the form factors' default depends on the scene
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

void App::compareWithReference(std::size_t from) {
    Side& side = sides_[from];
    Side& other = sides_[1 - from];
    try {
        const PipelineSpec reference = withReference(side.pipeline->spec(), side.reference);
        if (!other.pipeline) {
            other.pipeline = std::make_unique<Pipeline>("B", scene_, reference);
        } else {
            const PipelineSpec now = other.pipeline->spec();
            if (now.mesher != reference.mesher) other.pipeline->setMesher(reference.mesher);
            if (now.form_factors != reference.form_factors) other.pipeline->setFormFactors(reference.form_factors);
            if (now.solver != reference.solver) other.pipeline->setSolver(reference.solver);
        }
        other.pipeline->setStopAt(side.pipeline->stopAt());
        const PipelineSpec s = other.pipeline->spec();
        other.mesher.load(s.mesher);
        other.form_factors.load(s.form_factors);
        other.solver.load(s.solver);
        other.picked = side.picked;
        other.message.clear();
        side.message.clear();
        compare_ = true;
        other.pipeline->run();
        sides_[0].runs_version = -1;
    } catch (const rad::UserError& e) {
        side.message = e.what();
    }
}

void App::updateDifference() {
    if (!compare_ || !sides_[1].pipeline) {
        difference_ = Difference{};
        difference_of_ = {nullptr, nullptr};
        difference_series_.clear();
        series_of_ = {};
        return;
    }
    const Side& a = sides_[0];
    const Side& b = sides_[1];
    const std::string mesher_a = a.pipeline->spec().mesher, mesher_b = b.pipeline->spec().mesher;
    // The shown solutions, per element: again when either shown snapshot changed.
    if (a.shown.get() != difference_of_[0] || b.shown.get() != difference_of_[1]) {
        difference_of_ = {a.shown.get(), b.shown.get()};
        difference_ = differenceOf({a.shown.get(), shownMesh(a).get(), mesher_a}, {b.shown.get(), shownMesh(b).get(), mesher_b});
    }
    // The series over the current solves: again when either history changed.
    const std::array<HistoryKey, 2> histories{historyKey(a.history), historyKey(b.history)};
    if (histories != series_of_) {
        series_of_ = histories;
        difference_series_ = differenceSeries(a.history, b.history, mesher_a, mesher_b, isDirectSolver(a.pipeline->spec().solver),
                                              isDirectSolver(b.pipeline->spec().solver));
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

}  // namespace sandbox
