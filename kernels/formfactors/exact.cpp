// exact: the unoccluded form factor between two planar convex elements, the reference
// form-factor kernel (lecture, section 5: the double area integral without V(x, y)).
//
//   F_ij = 1/A_i * integral_Ai integral_Aj cos(theta_x) cos(theta_y) / (pi r^2) dA_y dA_x
//
// Accurate to 1e-6 relative (absolute floor 1e-12) for every pair, sharing an edge or a
// vertex included; F_ij and F_ji are computed independently, so reciprocity
// A_i F_ij = A_j F_ji is a real check. The method is in core/form_factor_math.h.
// It ignores occlusion: in a scene with occluders the driver warns how many pairs may be
// blocked. No parameters.
#include "core/form_factor_math.h"
#include "core/geometry.h"
#include "core/stages.h"

namespace rad {

class ExactFormFactors final : public FormFactorKernel {
public:
    // Blind to occluders: the driver asks the scene-level question for it (and warns).
    static constexpr FormFactorTraits kTraits{.occlusion = OcclusionUse::SceneLevel};

    explicit ExactFormFactors(const Params&) {}

    void prepare(const Mesh& mesh, const RunContext&) override {
        polygons_.clear();
        for (std::size_t i = 0; i < mesh.size(); ++i) polygons_.push_back(mesh.polygon(i));
        normals_.clear();
        centroids_.clear();
        for (const Element& e : mesh.elements) {
            normals_.push_back(e.normal);
            centroids_.push_back(e.centroid);
        }
    }

    void computeRow(std::size_t i, std::span<double> row, const RunContext&) const override {
        for (std::size_t j = 0; j < polygons_.size(); ++j) {
            if (j == i) continue;  // a planar element does not see itself
            // Cheap rejection: j wholly behind i's plane, or i wholly behind j's plane.
            if (!anyVertexInFront(polygons_[j], centroids_[i], normals_[i]) ||
                !anyVertexInFront(polygons_[i], centroids_[j], normals_[j]))
                continue;
            row[j] = exactFormFactor(polygons_[i], polygons_[j]);
        }
    }

    bool accountsForOcclusion() const override { return false; }

private:
    std::vector<std::vector<Vec3>> polygons_;
    std::vector<Vec3> normals_, centroids_;
};

}  // namespace rad

RAD_REGISTER_FORM_FACTORS(rad::ExactFormFactors, "exact",
                          "unoccluded polygon-to-polygon form factor to 1e-6 (reference)",
                          std::vector<rad::ParamSpec>{})
