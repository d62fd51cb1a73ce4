// The sandbox application: scripted mode (options.h): the state JSON, the frame-by-frame
// script (run, switch, pick, edit, scrub, screenshot, the fps benchmark) and the exit status.
#include "app.h"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "app_internal.h"

namespace sandbox {

using namespace app_detail;

// ---- Scripted mode --------------------------------------------------------------------

void App::writeState(const std::string& path) {
    nlohmann::json state;
    int w = 0, h = 0;
    glfwGetFramebufferSize(window_, &w, &h);
    state["window"] = {w, h};
    state["compare"] = compare_;
    state["font_scale"] = font_scale_;
    state["first_scene_frame_s"] = first_scene_frame_s_;  // since the App was made (scene loaded there); -1: none yet
    nlohmann::json views = nlohmann::json::object();
    if (show_scene_ && !show_figure_) views["scene"] = rectJson(sides_[0].view->rect());
    if (show_scene_ && !show_figure_ && compare_) views["scene_b"] = rectJson(sides_[1].view->rect());
    if (show_figure_) {
        views["figure"] = rectJson(figure_rect_);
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
                            {"running", s.running},
                            {"stage", s.stage},
                            {"effects_known", !s.effects.empty()},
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
            accuracy.update({{"face_max", r->facesMeasured() ? nlohmann::json(r->face_max) : nlohmann::json(nullptr)},
                             {"worst_face", r->worst_face},
                             {"surface_max", r->surface_max},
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
    if (compare_) {
        // The difference between the two shown solutions (compare_reference.h), and its series.
        nlohmann::json d = {{"available", difference_.available},
                            {"message", difference_.message},
                            {"per_element", "max over RGB of |B_A - B_B|"},
                            {"iteration_a", difference_.iteration_a},
                            {"iteration_b", difference_.iteration_b}};
        if (difference_.available) {
            d.update({{"max", difference_.max},
                      {"mean", difference_.mean},
                      {"max_b", difference_.max_b},  // over the elements that do not emit
                      {"max_b_all", difference_.max_b_all},
                      {"max_relative_to_max_b_all", difference_.max_b_all > 0 ? difference_.max / difference_.max_b_all : 0.0},
                      {"max_relative", difference_.relativeMax()},
                      {"mean_relative", difference_.relativeMean()},
                      {"max_element", difference_.max_element}});
            const long picked = sides_[0].picked;
            if (picked >= 0 && std::size_t(picked) < difference_.per_element.size())
                d["picked"] = difference_.per_element[std::size_t(picked)];
        }
        nlohmann::json series = nlohmann::json::array();
        for (const DifferencePoint& p : difference_series_) series.push_back({p.iteration, p.relative});
        d["series"] = series;  // [iteration, max |B_A - B_B| / max B of the non-emitters]
        state["difference"] = d;
    }
    if (plugin_watch_) state["plugin_watch"] = plugin_watch_->state();
    state["reference"] = {{"path", reference_.path.string()},
                          {"usable", reference_.usable()},
                          {"status", reference_.status}};
    {
        // The chart's colours of pipeline A's current run (its residual, its error curves).
        // Its index among the charted runs (those before a plug-in's reload are not charted).
        const std::size_t runs_a = sides_[0].pipeline->runs().size();
        const std::size_t run = runs_a ? runs_a - 1 - std::min(sides_[0].charted_from, runs_a - 1) : 0;
        const auto residual = chartColour(run), error = errorColour(run);
        state["convergence_chart"] = {{"true_error_shown", show_error_ && reference_.usable()},
                                      {"difference_points", convergence_->differencePointsDrawn()},
                                      {"error_curves", convergence_->errorCurvesDrawn()},
                                      {"runs_charted", convergence_->runsShown()},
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
    waiting_for_reload_ = false;  // until the Solving phase finds it still waiting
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
            bench_failed_ = fps < options_.benchmark_target_fps;
            // The one line (stdout), then what it was measured on (stderr).
            std::printf("fps while solving: %.1f (target %.0f), idle: %.1f, ratio to idle: %.2f\n", fps,
                        options_.benchmark_target_fps,
                        bench_baseline_fps_, ratio);
            std::fflush(stdout);
            std::fprintf(stderr,
                         "benchmark-fps: %s; %zu elements, window %dx%d, %zu frames in %.2f s (median frame %.1f ms) "
                         "while the solver ran %ld iterations%s; re-renders while solving: scene view %ld (last %.1f "
                         "ms), form-factor view %ld, convergence view %ld (views render only when their content "
                         "changes: snapshots at most %.0f/s, fewer while a redraw takes over a quarter of their period; the "
                         "chart at most 4/s)\n",
                         bench_failed_ ? "FAIL (below the target)" : "pass", end.elements, w, h, bench_frame_s_.size(),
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
            waiting_for_reload_ = true;  // the frame loop sleeps meanwhile (App::run)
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
