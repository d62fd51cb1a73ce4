// The sandbox application: each frame's layout and the windows it places (the pipeline
// panel, scene views, form factors, convergence, final gathering, a lesson's chart, the
// study plot, the figure, the scrubber).
#include "app.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>

#include "app_internal.h"
#include "core/geometry.h"

namespace fs = std::filesystem;

namespace sandbox {

using namespace app_detail;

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
    drawReferenceCompare(side);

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
    // Its bytes walk every snapshot's mesh: measured again only when the history changed.
    if (side.history_bytes_of != historyKey(side.history)) {
        side.history_bytes_of = historyKey(side.history);
        side.history_bytes = rad::historyBytes(side.history);
    }
    ImGui::Text("snapshot history %zu (%s)", side.history.size(), megabytes(side.history_bytes).c_str());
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

void App::drawReferenceCompare(Side& side) {
    // A plug-in's kernel in this pipeline: a reference kernel of its stage to compare it with.
    const std::array<bool, kStages> plugins = pluginStages(side.pipeline->spec());
    if (std::none_of(plugins.begin(), plugins.end(), [](bool p) { return p; })) return;
    for (int s = 0; s < kStages; ++s) {
        std::string& chosen = side.reference[std::size_t(s)];
        if (!plugins[std::size_t(s)]) {
            chosen.clear();
            continue;
        }
        if (chosen.empty()) chosen = defaultReference(s, *scene_);
        const std::string label = std::string("reference ") + kStageTitles[s];
        ImGui::SetNextItemWidth(ImGui::GetFontSize() * 9);
        if (ImGui::BeginCombo(label.c_str(), kernelName(chosen).c_str())) {
            for (const std::string& name : inTreeKernels(s))
                if (ImGui::Selectable(name.c_str(), name == kernelName(chosen))) chosen = name;
            ImGui::EndCombo();
        }
    }
    const std::size_t index = &side == &sides_[0] ? 0 : 1;
    if (ImGui::Button("Compare with the reference")) compareWithReference(index);
    helpMarker(std::string("Compare mode: pipeline ") + (index == 0 ? "B" : "A") +
               " becomes this one with the plug-in's kernel replaced by the reference chosen above (in-tree kernels "
               "only). Colour by 'difference to the other pipeline' to see |B_A - B_B| per element (the largest of "
               "the three channels); the convergence chart draws its maximum, relative to max B of the elements that do not emit, per iteration.");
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
        if (display_.colouring == Colouring::Difference) {
            ImGui::PushTextWrapPos(0);
            if (!compare_) ImGui::TextDisabled("(turn compare mode on: the difference is to pipeline B)");
            else if (!difference_.available) ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "%s", difference_.message.c_str());
            else
                ImGui::Text("|B_A - B_B| (max over RGB): max %.3g (%.3g of the non-emitters' max B, element %ld), mean %.3g",
                            difference_.max, difference_.relativeMax(), difference_.max_element, difference_.mean);
            ImGui::PopTextWrapPos();
        }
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
        const char* surface = mesh.surfaces[std::size_t(e.surface)].name.c_str();
        // Compare mode on the same mesh: both pipelines' B of the element and their difference.
        const Side& a = sides_[0];
        const Side& o = sides_[1];
        const std::size_t i = std::size_t(side.picked);
        if (compare_ && difference_.available && i < difference_.per_element.size() && a.shown && o.shown &&
            i < a.shown->radiosity.size() && i < o.shown->radiosity.size()) {
            const rad::Rgb ba = a.shown->radiosity[i], bb = o.shown->radiosity[i];
            ImGui::Text("element %ld (%s): |B_A - B_B| = %.3g (max over RGB)", side.picked, surface,
                        difference_.per_element[i]);
            ImGui::Text("B_A = (%.4g, %.4g, %.4g)   B_B = (%.4g, %.4g, %.4g)", ba.r, ba.g, ba.b, bb.r, bb.g, bb.b);
        } else {
            ImGui::Text("element %ld (%s): B = (%.4g, %.4g, %.4g)", side.picked, surface, b.r, b.g, b.b);
        }
    } else {
        ImGui::TextDisabled("drag: orbit, wheel: zoom, click: pick an element");
    }
    if (display_.colouring == Colouring::Difference && !difference_.available) {
        ImGui::PushTextWrapPos(0);
        ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "no difference shown: %s",
                           compare_ ? difference_.message.c_str() : "compare mode is off");
        ImGui::PopTextWrapPos();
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
    highlightIfPointedAt("scene");  // a lesson step's chosen iterations are the scene's, tile by tile
    figure_rect_ = {pos.x, pos.y, pos.x + size.x, pos.y + size.y};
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

}  // namespace sandbox
