// The form-factor view, for the picked element i:
//   * the scene coloured by F_ij on a log scale, with a scalar bar (a SceneView);
//   * the row sum sum_j F_ij (1 in a closed scene) and the reciprocity error
//     max_j |A_i F_ij - A_j F_ji| / (A_i F_ij), which needs F_ji for every j that i sees:
//     the rows j with F_ij > 0 that no solver has needed yet (a shooting solve computes
//     only the rows it shot) are computed on demand on a background thread of the
//     pipeline (Pipeline::computeRows), with a progress bar, when an element is picked;
//   * the N x N matrix as a log-scale heat map image, block maxima for large N;
//   * where kernels/formfactors/hemicube.h exists: the element's hemicube item buffer
//     (five faces unfolded into a cross), coloured by element id or by radiosity.
// Rows are read through FormFactorMatrix::row (thread-safe, computed on first use).
#pragma once

#include <memory>
#include <string>

#include "gl_util.h"
#include "pipeline.h"
#include "scene_view.h"

namespace sandbox {

struct FormFactorStats {
    long element = -1;
    double row_sum = 0;
    double reciprocity_error = -1;  // < 0: not known (column i not computed)
    long reciprocity_worst = -1;    // the j of the maximum
    std::size_t rows_computed = 0, size = 0;
    std::size_t rows_needed = 0, rows_ready = 0;  // rows j with F_ij > 0, and how many are done
};

class FormFactorView {
public:
    FormFactorView();
    // Follow the pipeline's matrix and the picked element (call once a frame).
    void update(Pipeline& pipeline, long picked, const DisplaySettings& display,
                const std::shared_ptr<const rad::Snapshot>& snapshot);
    // Draws the three parts into the current ImGui window, filling `size`.
    void draw(ImVec2 size, Pipeline& pipeline);

    SceneView& scene() { return scene_; }
    const FormFactorStats& stats() const { return stats_; }
    const Texture& heatMap() const { return heat_map_; }
    const Texture& hemicube() const { return hemicube_; }
    const Rect& heatMapRect() const { return heat_rect_; }
    const Rect& hemicubeRect() const { return hemicube_rect_; }
    bool hasHemicube() const;
    bool heatMapReady() const { return heat_ready_; }
    bool hemicubeReady() const { return hemicube_ready_; }
    int hemicubeResolution() const { return hemicube_resolution_; }
    void setHemicubeResolution(int n) {
        if (n != hemicube_resolution_) hemicube_key_ = -2;
        hemicube_resolution_ = n;
    }
    bool hemicubeByRadiosity = false;  // colour the item buffer by B instead of by id
    // The resolution of the pipeline's hemicube kernel (0 with another kernel), and whether
    // the picture follows it (else the slider's N is used).
    int kernelResolution() const { return kernel_resolution_; }
    bool follow_kernel = true;
    void setFontScale(float scale) { scene_.setFontScale(scale); }

private:
    void buildHeatMap(rad::FormFactorMatrix& matrix);
    void computeReciprocity(const rad::Mesh& mesh, rad::FormFactorMatrix& matrix);
    void buildHemicube(const rad::Mesh& mesh, long element, const rad::Snapshot* snapshot,
                       const DisplaySettings& display);

    SceneView scene_;
    Texture heat_map_, hemicube_;
    Rect heat_rect_{}, hemicube_rect_{};
    FormFactorStats stats_;
    long ff_generation_ = -1, row_element_ = -2;
    std::size_t heat_rows_ = 0;
    std::vector<double> row_;               // F_i* of the picked element
    std::vector<std::size_t> needed_rows_;  // j with F_ij > 0
    bool rows_requested_ = false;
    bool heat_ready_ = false, hemicube_ready_ = false;
    long hemicube_key_ = -2;
    bool hemicube_colour_mode_ = false;
    const rad::Snapshot* hemicube_snapshot_ = nullptr;
    // The item buffer of the picked element: per face width, height and element ids.
    struct ItemFace {
        int width = 0, height = 0;
        std::vector<int> element;
    };
    std::vector<ItemFace> items_;
    void colourHemicube(const rad::Snapshot* snapshot, const DisplaySettings& display);
    int hemicube_resolution_ = 64;
    int kernel_resolution_ = 0;
};

}  // namespace sandbox
