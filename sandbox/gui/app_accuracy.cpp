// The sandbox application: the true error against the scene's reference (accuracy.h), and
// the study plot (study_view.h) whose points load a configuration into pipeline A.
#include "app.h"

#include <imgui.h>

#include <string>

#include "app_internal.h"

namespace sandbox {

using namespace app_detail;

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
                                "): the worst relative error of a face's mean radiosity (a surface's connected set of coplanar "
                                "polygons: a block has five) and of a surface's, the area-weighted mean of "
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

}  // namespace sandbox
