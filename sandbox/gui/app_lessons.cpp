// The sandbox application: lessons (lesson_panel.h). The menu bar, opening a lesson, applying
// a step to pipeline A (scene, kernels, actions, views) and the --lesson-step walk.
#include "app.h"

#include <imgui.h>

#include <algorithm>
#include <cstdio>

#include "app_internal.h"

namespace sandbox {

using namespace app_detail;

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
            if (ImGui::MenuItem(label.c_str(), nullptr, current, entry.error.empty()))
                openLesson(entry.folder.string());
            if (!entry.error.empty() && ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
                ImGui::SetTooltip("%s", entry.error.c_str());
        }
        ImGui::Separator();
        if (ImGui::MenuItem(cs ? "Zavřít lekci" : "Close the lesson", nullptr, false,
                            lessons_.isOpen()) &&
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
        lessons_.open(path);  // cancels a measurement of the lesson open before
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
        // A step that shows chosen iterations of the solve (the headless lesson's tiles, e.g. the
        // lecture's 1, 2, 24, 100): the figure layout in the scene view's place, a tile per
        // iteration of pipeline A (of B too in compare mode), each the snapshot at that iteration.
        if (named("scene") && show.iterations.size() > 1) {
            figure_->setIterations(std::vector<long>(show.iterations.begin(), show.iterations.end()));
            show_figure_ = true;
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

}  // namespace sandbox
