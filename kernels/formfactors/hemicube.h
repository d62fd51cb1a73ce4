// hemicube: form factors by rasterising the scene onto a hemicube at each element's
// centroid (Cohen & Greenberg 1985). The method and its assumptions are described at the
// top of hemicube.cpp; this header exposes the kernel and its item buffer, so that the
// sandbox can show what an element "sees".
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <vector>

#include "core/stages.h"

namespace rad {

// Item-buffer values besides element ids (>= 0).
inline constexpr int kHemicubeNothing = -1;   // no surface along this pixel's ray
inline constexpr int kHemicubeBackFace = -2;  // the back of a surface: it blocks, F goes to no one

// One face of the hemicube. Pixel (col, row) is element[row * width + col].
//   face 0 (top):   width = height = N, the plane w = 1 above the element; col runs along
//                   the frame's u axis, row along v, both over [-1, 1].
//   faces 1..4:     width N, height N/2, the side planes u = +1, u = -1, v = +1, v = -1;
//                   col runs over [-1, 1] across the face, row over [0, 1] from the
//                   element's horizon (row 0) up to the top face's edge.
struct HemicubeFace {
    int width = 0, height = 0;
    std::vector<int> element;               // element id, kHemicubeNothing or kHemicubeBackFace
    std::vector<float> delta_form_factor;   // the pixel's form factor from the centre (sums to 1 over all faces)
};

struct HemicubeView {
    std::array<HemicubeFace, 5> faces;
    Vec3 origin{0.0};                        // the element's centroid
    Vec3 u{0.0}, v{0.0}, normal{0.0};        // the right-handed frame (u x v = normal)
};

// The delta form factors of one hemicube: for each face, width * height values, the exact
// integral of cos(theta) / (pi r^2) over the pixel (sum over all faces: 1 to rounding).
// Shared, computed once per resolution.
struct HemicubeDeltaTable {
    int resolution = 0;
    std::array<std::vector<float>, 5> face;
};
std::shared_ptr<const HemicubeDeltaTable> hemicubeDeltaTable(int resolution);

// The classical per-pixel approximation (Cohen & Greenberg): the cosine-weighted solid angle
// at the pixel centre times the pixel area, dA = (2 / N)^2.
//   top face  (x, y in [-1, 1]):          dF = dA / (pi (x^2 + y^2 + 1)^2)
//   side face (y in [-1, 1], z in [0, 1]): dF = z dA / (pi (y^2 + z^2 + 1)^2)
// Its sum over all pixels tends to 1 as O(1/N^2); the kernel uses the exact table above.
double hemicubeMidpointDeltaFormFactor(int face, int col, int row, int resolution);

class HemicubeFormFactors final : public FormFactorKernel {
public:
    explicit HemicubeFormFactors(const Params& params);
    explicit HemicubeFormFactors(int resolution);  // throws UserError unless even, in [8, 4096]
    ~HemicubeFormFactors() override;

    void prepare(const Mesh& mesh, const RunContext& context) override;
    void computeRow(std::size_t i, std::span<double> row, const RunContext& context) const override;
    bool accountsForOcclusion() const override { return true; }
    nlohmann::json statistics() const override;

    // The item buffer of element i (after prepare); the same rendering computeRow sums.
    HemicubeView render(std::size_t i) const;
    int resolution() const { return resolution_; }

    struct Impl;  // prepared geometry and scratch buffers (hemicube.cpp)

private:
    // touching=exact: a row's entries for the elements that share a vertex with it and that no
    // third polygon can come between take the exact area-to-area F (hemicube.cpp).
    void takeTouchingPairsExactly(std::size_t i, std::span<double> row, double covered) const;
    // F_ij to emitting elements j by reciprocity from their own rows (hemicube.cpp).
    void prepareReciprocalEmitters(const Mesh& mesh);
    void applyReciprocalEmitters(std::size_t i, std::span<double> row) const;

    int resolution_;
    bool exact_touching_ = false;  // HemicubeFormFactors(N): the plain hemicube; the registry default is touching=exact
    bool reciprocal_emitters_ = true;
    std::unique_ptr<Impl> impl_;
};

// One-off convenience: prepare a kernel on `mesh` and render element i.
HemicubeView renderHemicube(const Mesh& mesh, std::size_t i, int resolution);

}  // namespace rad
