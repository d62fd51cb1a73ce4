// The sandbox application: Export (every view as a PNG, the state, the snapshots, and per
// pipeline the glTF bake scene.glb and the web page scene.html of `radiosity export`, and in
// compare mode figure.html, both pipelines side by side).
#include "app.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "app_internal.h"
#include "cli/gltf_bake.h"
#include "cli/web_page.h"
#include "io/output.h"
#include "lessons/lesson.h"

namespace fs = std::filesystem;

namespace sandbox {

using namespace app_detail;

namespace {

// What `radiosity export` makes of a solve folder, from the pipeline's own state: OUT/scene.glb
// (the shown solution) and OUT/scene.html (the frames `png` marks: the snapshots the export
// draws as PNGs), both of the shown snapshot's mesh; snapshots of another mesh (before a
// refinement) are left out of the page. OUT/convergence.csv must be written already (the page's chart).
struct Bake {
    rad::cli::SolveFolder solved;
    std::vector<rad::cli::BakeFrame> frames;  // the page's
    rad::cli::Baked baked;                    // the page's
};

std::optional<Bake> writeBakes(const fs::path& out, const rad::Scene& scene, const Pipeline& pipeline, const rad::Mesh& mesh,
                               const std::vector<std::shared_ptr<const rad::Snapshot>>& history, const std::vector<bool>& png,
                               const std::shared_ptr<const rad::Snapshot>& shown, rad::lessons::Language language) {
    if (!shown || shown->radiosity.size() != mesh.size()) return std::nullopt;
    Bake bake;
    rad::cli::SolveFolder& solved = bake.solved;
    solved.folder = out;
    solved.scene = std::make_shared<const rad::Scene>(scene);
    solved.mesh = mesh;
    solved.radiosity = shown->radiosity;
    const PipelineSpec spec = pipeline.spec();
    const rad::StageTimes times = pipeline.status().times;
    solved.run = {{"kernels", {{"mesher", {{"spec", spec.mesher}}}, {"form_factors", {{"spec", spec.form_factors}}},
                               {"solver", {{"spec", spec.solver}}}}},
                  {"times_s", {{"mesh", times.mesh_s}, {"form_factors", times.form_factors_s}, {"solve", times.solve_s}}}};
    const rad::DisplayChoice display = rad::chooseDisplay("gouraud", "export");
    rad::RunContext context;
    std::vector<rad::cli::BakeFrame> frames{{"solution", shown->iteration, shown->radiosity}};
    rad::cli::BakeStatistics statistics;
    rad::cli::exportGltf(out / "scene.glb", solved, display, frames, context, statistics);
    frames.clear();
    for (std::size_t i = 0; i < history.size(); ++i) {
        const auto& snap = history[i];
        const bool same_mesh = !snap->mesh || snap->mesh.get() == &mesh || snap->mesh->size() == mesh.size();
        if (png[i] && same_mesh && snap->radiosity.size() == mesh.size())
            frames.push_back({"iteration " + std::to_string(snap->iteration), snap->iteration, snap->radiosity});
    }
    if (frames.empty()) frames.push_back({"solution", shown->iteration, shown->radiosity});
    bake.baked = rad::cli::bakeScene(solved, display, frames, context);
    bake.frames = std::move(frames);
    rad::cli::writeWebPage(out / "scene.html", solved, bake.baked, bake.frames, rad::lessons::code(language));
    return bake;
}

}  // namespace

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
        std::vector<std::optional<Bake>> bakes(compare_ ? 2 : 1);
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
                bakes[std::size_t(k)] =
                    writeBakes(out, side.pipeline->scene(), *side.pipeline, *mesh, history, png, shown, lessons_.language());
            }
            writePng((out / (k == 0 ? "scene.png" : "scene_b.png")).string(), side.view->capture());
        }
        // Compare mode: the lecture figure's page, both pipelines side by side (linked cameras and slider).
        if (compare_ && bakes[0] && bakes[1]) {
            std::vector<rad::cli::PageSide> page_sides;
            for (int k = 0; k < 2; ++k)
                page_sides.push_back({&bakes[std::size_t(k)]->solved, &bakes[std::size_t(k)]->baked, &bakes[std::size_t(k)]->frames,
                                      sides_[std::size_t(k)].pipeline->label() + ": " + sides_[std::size_t(k)].pipeline->spec().solver});
            rad::cli::writeWebPage(fs::path(dir) / "figure.html", page_sides, rad::lessons::code(lessons_.language()));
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

}  // namespace sandbox
