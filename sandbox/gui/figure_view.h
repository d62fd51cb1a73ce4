// The lecture's figure: two pipelines, each at the same few iterations, in a grid of
// scene views. Top row pipeline A, bottom row pipeline B (compare mode), one column per
// figure iteration (the preset's stop_at, default 1, 2, 24, 100): for the lecture,
// Gauss-Seidel gathering one row per iteration above progressive radiosity (Southwell
// shooting). Every tile is a SceneView of its own (VTK, its own framebuffer) that shares
// scene view A's camera, coloured like the scene view by radiosity, and shows the
// pipeline's snapshot at (or, while the solve has not got there, last before) its
// iteration, labelled with the solver and the iteration it shows. Tiles re-render only
// when what they show changes: a new snapshot for their iteration, the display settings,
// the camera.
//
// compose() renders every tile again at a fixed size, off screen, and joins them into one
// image: the figure as one PNG (Export writes it as figure.png).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pipeline.h"
#include "scene_view.h"

namespace sandbox {

// "gauss_seidel:tolerance=1e-06,step=row" -> "Gauss-Seidel (1 row/it)", "southwell" -> "progressive
// (Southwell)", etc.: short enough for a tile's caption.
std::string solverTitle(const std::string& spec);

class FigureView {
public:
    static constexpr int kRows = 2;

    FigureView(vtkCamera* shared_camera);
    // The figure's iterations (one column each; at most 8 are shown).
    void setIterations(std::vector<long> iterations);
    const std::vector<long>& iterations() const { return iterations_; }
    // Row `row` (0: A, 1: B) from a pipeline and its snapshot history; null: an empty row.
    void update(int row, const Pipeline* pipeline, long mesh_generation,
                const std::vector<std::shared_ptr<const rad::Snapshot>>& history, const DisplaySettings& display,
                float font_scale);
    // Draws the grid into the current ImGui window, filling `size`.
    void draw(ImVec2 size);
    int columns() const { return int(iterations_.size()); }
    SceneView& tile(int row, int column) { return *tiles_[std::size_t(row * kMaxColumns + column)]; }
    // The iteration the tile's snapshot is at (-1: none yet).
    long shownIteration(int row, int column) const { return shown_[std::size_t(row * kMaxColumns + column)]; }
    bool rowUsed(int row) const { return used_[std::size_t(row)]; }
    // Every tile rendered at tile_w x tile_h, joined into one image (2 px gaps).
    Image compose(int tile_w, int tile_h);

private:
    static constexpr int kMaxColumns = 8;
    std::vector<long> iterations_{1, 2, 24, 100};
    std::vector<std::unique_ptr<SceneView>> tiles_;
    std::vector<long> shown_;
    bool used_[kRows] = {false, false};
    float tile_width_ = 400;  // on screen, last drawn
};

}  // namespace sandbox
