// Point-to-point form factors, centroid to centroid, without the receiver's cosine:
// F_ij = cos(theta_i) A_j / (pi r^2) instead of cos(theta_i) cos(theta_j) A_j / (pi r^2).
#include <cmath>
#include <numbers>
#include <span>

#include "core/plugin.h"
#include "core/stages.h"

RAD_PLUGIN()

namespace {

using namespace rad;

class OneCosine final : public FormFactorKernel {
public:
    explicit OneCosine(const Params&) {}
    void prepare(const Mesh& mesh, const RunContext&) override { mesh_ = &mesh; }
    void computeRow(std::size_t i, std::span<double> row, const RunContext&) const override {
        const Element& from = mesh_->elements[i];
        for (std::size_t j = 0; j < row.size(); ++j) {
            const Element& to = mesh_->elements[j];
            const Vec3 r = to.centroid - from.centroid;
            const double d2 = glm::dot(r, r);
            if (j == i || d2 == 0.0) continue;
            const double cos_i = glm::dot(from.normal, r) / std::sqrt(d2), cos_j = -glm::dot(to.normal, r) / std::sqrt(d2);
            if (cos_i <= 0.0 || cos_j <= 0.0) continue;
            row[j] = cos_i * to.area / (std::numbers::pi * d2);  // cos_j left out: wrong
        }
    }
    bool accountsForOcclusion() const override { return false; }

private:
    const Mesh* mesh_ = nullptr;
};

}  // namespace

RAD_REGISTER_FORM_FACTORS(OneCosine, "one_cosine", "wrong: no cos(theta_j)", std::vector<rad::ParamSpec>{})
