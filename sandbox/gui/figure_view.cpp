// The lecture's figure: pipelines A and B at the figure's iterations, one tile each.
#include "figure_view.h"

#include <algorithm>
#include <cstring>

#include <imgui.h>

namespace sandbox {

std::string solverTitle(const std::string& spec) {
    const std::string name = spec.substr(0, spec.find(':'));
    const bool row = spec.find("step=row") != std::string::npos;
    if (name == "gauss_seidel") return row ? "Gauss-Seidel (1 row/it)" : "Gauss-Seidel (sweeps)";
    if (name == "jacobi") return row ? "Jacobi (1 row/it)" : "Jacobi (sweeps)";
    if (name == "southwell") return "progressive (Southwell)";
    if (name == "direct") return "direct (LU)";
    return name;
}

FigureView::FigureView(vtkCamera* shared_camera) {
    for (int k = 0; k < kRows * kMaxColumns; ++k) {
        auto tile = std::make_unique<SceneView>();
        tile->shareCamera(shared_camera);  // the figure looks like scene view A
        tile->setBarAllowed(false);
        tiles_.push_back(std::move(tile));
    }
    shown_.assign(tiles_.size(), -1);
}

void FigureView::setIterations(std::vector<long> iterations) {
    if (iterations.empty()) iterations = {1, 2, 24, 100};
    if (iterations.size() > std::size_t(kMaxColumns)) iterations.resize(std::size_t(kMaxColumns));
    iterations_ = std::move(iterations);
}

void FigureView::update(int row, const Pipeline* pipeline, long mesh_generation,
                        const std::vector<std::shared_ptr<const rad::Snapshot>>& history,
                        const DisplaySettings& display, float font_scale) {
    used_[row] = pipeline != nullptr;
    if (!pipeline) return;
    DisplaySettings settings = display;
    // A figure of radiosity: the scalar colourings (F_ij of a picked element...) belong
    // to the scene view.
    settings.colouring = Colouring::Radiosity;
    const std::string title = pipeline->label() + ": " + solverTitle(pipeline->spec().solver);
    for (int c = 0; c < columns(); ++c) {
        SceneView& view = tile(row, c);
        view.setSettings(settings);
        // Captions shrink with narrow tiles (they hold two lines across the tile).
        view.setFontScale(font_scale * std::clamp(tile_width_ / 400.0f, 0.6f, 1.0f));
        const long target = iterations_[std::size_t(c)];
        // The snapshot at the figure's iteration, else the last one before it.
        std::shared_ptr<const rad::Snapshot> best;
        for (const auto& s : history)
            if (s->iteration <= target) best = s;
        // Each tile draws the mesh of its snapshot (a refining mesher's run has several).
        view.setMesh(best && best->mesh ? best->mesh : pipeline->mesh(), mesh_generation);
        view.setSnapshot(best);
        shown_[std::size_t(row * kMaxColumns + c)] = best ? best->iteration : -1;
        std::string caption = title + "\niteration " + std::to_string(target);  // two short lines: narrow tiles
        if (!best) caption += "  (not solved yet)";
        else if (best->iteration != target) caption += "  (solving: at " + std::to_string(best->iteration) + ")";
        view.setCaption(caption);
    }
}

void FigureView::draw(ImVec2 size) {
    const ImGuiStyle& style = ImGui::GetStyle();
    const int rows = used_[1] ? 2 : 1, cols = std::max(1, columns());
    const float w = std::floor((size.x - (cols - 1) * style.ItemSpacing.x) / cols);
    const float h = std::floor((size.y - (rows - 1) * style.ItemSpacing.y) / rows);
    tile_width_ = w;
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            if (c > 0) ImGui::SameLine();
            tile(r, c).show(ImVec2(std::max(w, 8.0f), std::max(h, 8.0f)));  // drag: orbits every tile
        }
}

Image FigureView::compose(int tile_w, int tile_h) {
    const int rows = used_[1] ? 2 : 1, cols = std::max(1, columns()), gap = 2;
    Image out;
    out.width = cols * tile_w + (cols - 1) * gap;
    out.height = rows * tile_h + (rows - 1) * gap;
    out.rgba.assign(std::size_t(out.width) * out.height * 4, 255);  // white gaps
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const Image tile_image = tile(r, c).captureAt(tile_w, tile_h);
            const int x0 = c * (tile_w + gap), y0 = r * (tile_h + gap);
            for (int y = 0; y < tile_image.height && y0 + y < out.height; ++y)
                std::memcpy(out.rgba.data() + (std::size_t(y0 + y) * out.width + x0) * 4,
                            tile_image.rgba.data() + std::size_t(y) * tile_image.width * 4,
                            std::size_t(std::min(tile_image.width, out.width - x0)) * 4);
        }
    return out;
}

}  // namespace sandbox
