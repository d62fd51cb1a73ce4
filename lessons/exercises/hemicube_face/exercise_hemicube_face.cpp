// exercise_hemicube_face: form factors with occlusion by the hemicube (Cohen & Greenberg 1985;
// lecture, section 4; the exercise sheet: sheet.md, sheet.cs.md).
//
// A unit hemicube stands on the centroid of element i: a top face (the plane w = 1, N x N pixels)
// and four side faces (N x N/2 pixels each). The sandbox's rasteriser draws every other element
// onto its faces with a z-buffer, so each pixel shows the nearest element seen through it. Each
// pixel p carries a delta form factor, the form factor from the centre to the pixel,
//
//   dF_p = cos(theta_i) cos(theta_p) / (pi r^2) dA,     dA = (2 / N)^2,
//
// and F_ij is the sum of the dF_p of the pixels that show element j. Occluders are seen (the
// nearest element wins each pixel); F is the point-to-area form factor from the centroid.
//
// Parameter: resolution (N, even). Reference: Cohen & Wallace, Radiosity and Realistic Image
// Synthesis, section 4.9; the solution is the sandbox's `hemicube` (kernels/formfactors/hemicube.cpp),
// whose exact per-pixel integrals your midpoint values approximate.
//
// Write the lines between `>>> your lines` and `<<< your lines`, then build and grade:
//   cmake --build BUILD && radiosity --plugin BUILD/exercise_hemicube_face.so check form-factors:exercise_hemicube_face
#include <memory>
#include <numbers>
#include <span>
#include <vector>

#include "core/plugin.h"
#include "core/stages.h"
#include "formfactors/hemicube.h"  // the rasteriser: HemicubeFormFactors::render(i)

RAD_PLUGIN()  // the plug-in interface version this file is compiled against

namespace {

using namespace rad;

class ExerciseHemicubeFace final : public FormFactorKernel {
public:
    explicit ExerciseHemicubeFace(const Params& params)
        : rasteriser_(std::make_unique<HemicubeFormFactors>(int(params.integer("resolution")))) {}

    void prepare(const Mesh& mesh, const RunContext& context) override { rasteriser_->prepare(mesh, context); }

    // Row i: row[j] = F_ij (row arrives zeroed). Rows are computed in parallel.
    void computeRow(std::size_t i, std::span<double> row, const RunContext& context) const override {
        (void)context;
        const HemicubeView view = rasteriser_->render(i);  // which element each pixel shows
        for (int f = 0; f < 5; ++f) addFace(view.faces[std::size_t(f)], f == 0, row);
    }

    bool accountsForOcclusion() const override { return true; }

private:
    // One face's pixels, pixel (col, row) showing element face.element[row * width + col]
    // (negative: nothing, or the back of a surface, which blocks but receives nothing).
    //   top face:   width = height = N; its pixel centre is at (x, y, 1) with x, y in [-1, 1],
    //               col running along x, row along y;
    //   side faces: width N, height N/2; the pixel centre is at (y, z) on a side plane 1 from the
    //               centre, y in [-1, 1] across (col), z in [0, 1] up from the horizon (row).
    static void addFace(const HemicubeFace& face, bool top, std::span<double> row) {
        const double half = face.width / 2;   // N / 2 pixels per unit length
        const double dA = 1.0 / (half * half);  // a pixel's area, (2 / N)^2
        for (int r = 0; r < face.height; ++r)
            for (int c = 0; c < face.width; ++c) {
                const int j = face.element[std::size_t(r) * std::size_t(face.width) + std::size_t(c)];
                if (j < 0) continue;  // nothing there, or a back face: no F_ij
                double dF = 0.0;      // this pixel's delta form factor
                // >>> your lines: the pixel centre's coordinates (x, y on the top face; y, z on a
                // side), its delta form factor dF (cos(theta_i) cos(theta_p) / (pi r^2) dA), added to row[j]
                // <<< your lines
                (void)top, (void)dA, (void)dF, (void)row;
            }
    }

    std::unique_ptr<HemicubeFormFactors> rasteriser_;
};

std::vector<ParamSpec> parameters() {
    return {ParamSpec::integer("resolution", 128, 8, 1024, "pixels across the top face (even); side faces N x N/2")};
}

}  // namespace

RAD_REGISTER_FORM_FACTORS(ExerciseHemicubeFace, "exercise_hemicube_face",
                          "the hemicube exercise: F_ij = sum of the delta form factors of the pixels showing j", parameters())
