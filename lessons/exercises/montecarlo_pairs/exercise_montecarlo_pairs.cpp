// exercise_montecarlo_pairs: form factors with occlusion by Monte Carlo integration over point
// pairs (lecture, section 4; the exercise sheet: sheet.md, sheet.cs.md).
//
//   F_ij = 1/A_i int_Ai int_Aj V(x, y) cos(theta_x) cos(theta_y) / (pi r^2) dA_y dA_x
//        ~ A_j / N sum_k V(x_k, y_k) cos(theta_xk) cos(theta_yk) / (pi r_k^2)
//
// with N point pairs x_k on A_i and y_k on A_j, uniform by area, and V(x, y) = 1 when no surface
// lies between x and y (one shadow ray). Unbiased; its error falls as 1 / sqrt(N), except for
// elements that touch (share an edge or a vertex): there the weight grows like 1/r^2 and its
// variance is infinite, so the estimate of such a pair stays unreliable at any N. This kernel
// gives those pairs their exact form factor (core/form_factor_math.h) when nothing can come
// between them, and estimates every other pair, as the sandbox's `montecarlo:strategy=pairs` does.
//
// Parameter: samples (N, point pairs per element pair). Random numbers keyed by (the run's
// seed, i, j): the same seed gives the same rows on any thread count. Reference: Cohen &
// Wallace, Radiosity and Realistic Image Synthesis, chapter 4; the solution is the sandbox's
// `montecarlo:strategy=pairs` (kernels/formfactors/montecarlo.cpp).
//
// Write the lines between `>>> your lines` and `<<< your lines`, then build and grade:
//   cmake --build BUILD && radiosity --plugin BUILD/exercise_montecarlo_pairs.so check form-factors:exercise_montecarlo_pairs
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <span>
#include <utility>
#include <vector>

#include "core/form_factor_math.h"
#include "core/occlusion.h"
#include "core/plugin.h"
#include "core/random.h"
#include "core/services.h"
#include "core/stages.h"
#include "formfactors/embree_scene.h"  // the run's Embree scene and ElementSampler

RAD_PLUGIN()  // the plug-in interface version this file is compiled against

namespace {

using namespace rad;

class ExerciseMonteCarloPairs final : public FormFactorKernel {
public:
    explicit ExerciseMonteCarloPairs(const Params& params) : samples_(std::uint64_t(params.integer("samples"))) {}

    void prepare(const Mesh& mesh, const RunContext& context) override {
        mesh_ = &mesh;
        samplers_.clear();
        polygons_.clear();
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            polygons_.push_back(mesh.polygon(i));
            samplers_.emplace_back(polygons_.back());
        }
        // The run's shared ray-tracing scene when it has one, else our own.
        own_scene_.reset();
        if (!context.services) own_scene_ = std::make_unique<EmbreeScene>(mesh);
        scene_ = context.services ? &context.services->rays() : own_scene_.get();
        // Which pairs of input polygons a third one might come between: the others need no shadow ray.
        // (The driver's analysis where it hands one, else our own; rows are made as they are read.)
        own_occlusion_.reset();
        if (!context.occlusion) own_occlusion_ = std::make_unique<OcclusionAnalysis>(mesh);
        occlusion_ = context.occlusion ? context.occlusion : own_occlusion_.get();
    }

    // Row i: row[j] = F_ij (row arrives zeroed). Rows are computed in parallel.
    void computeRow(std::size_t i, std::span<double> row, const RunContext& context) const override {
        const FlushDenormalsGuard guard;  // what Embree expects on a thread that traces
        const Element& a = mesh_->elements[i];
        for (std::size_t j = 0; j < row.size(); ++j) {
            if (j == i) continue;  // a planar element does not see itself
            const Element& b = mesh_->elements[j];
            if (touching(polygons_[i], polygons_[j]) && !occlusion_->mayBeBlocked(a.polygon, b.polygon)) {
                row[j] = exactFormFactor(polygons_[i], polygons_[j]);  // infinite variance: not estimated
                continue;
            }
            Rng rng(context.seed, i, j);  // this pair's own random numbers
            double sum = 0.0;             // sum_k V cos(theta_x) cos(theta_y) / (pi r^2)
            // >>> your lines: N point pairs, x_k = samplers_[i].sample(u1, u2) on A_i and y_k on A_j
            // (u1, u2, ... = rng.uniform(), drawn in that order), each one's weight summed where both
            // cosines are positive and visible(x, y, a, b); then F_ij into row[j]
            // <<< your lines
            (void)a, (void)b, (void)rng, (void)sum;
        }
    }

    bool accountsForOcclusion() const override { return true; }

private:
    // V(x, y): 1 when no surface lies between x on element a and y on element b (a shadow ray
    // whose ends are lifted off both surfaces along their normals).
    bool visible(const Vec3& x, const Vec3& y, const Element& a, const Element& b) const {
        if (!occlusion_->mayBeBlocked(a.polygon, b.polygon)) return true;  // nothing can come between
        const auto from = scene_->toLocal(x + a.normal * scene_->offset());
        const auto to = scene_->toLocal(y + b.normal * scene_->offset());
        RTCIntersectContext ray_context;
        rtcInitIntersectContext(&ray_context);
        RTCRay ray{};
        ray.org_x = from[0], ray.org_y = from[1], ray.org_z = from[2];
        ray.dir_x = to[0] - from[0], ray.dir_y = to[1] - from[1], ray.dir_z = to[2] - from[2];
        ray.tnear = 0.0f, ray.tfar = 1.0f, ray.mask = 0xFFFFFFFFu;  // the segment from x to y
        rtcOccluded1(scene_->handle(), &ray_context, &ray);
        return ray.tfar >= 0.0f;  // Embree sets tfar = -inf when something blocks it
    }

    // Do two elements touch: a vertex of one on an edge (or a vertex) of the other?
    static bool touching(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
        for (const auto& [p, q] : {std::pair{&a, &b}, std::pair{&b, &a}})
            for (const Vec3& v : *p)
                for (std::size_t k = 0; k < q->size(); ++k) {
                    const Vec3 e0 = (*q)[k], e = (*q)[(k + 1) % q->size()] - e0;
                    const double t = std::clamp(glm::dot(v - e0, e) / glm::dot(e, e), 0.0, 1.0);
                    if (glm::length(v - (e0 + t * e)) <= 1e-9 * glm::length(e)) return true;
                }
        return false;
    }

    std::uint64_t samples_;
    const Mesh* mesh_ = nullptr;
    std::vector<std::vector<Vec3>> polygons_;  // each element's vertices
    std::vector<ElementSampler> samplers_;     // uniform-by-area points on each element
    const EmbreeScene* scene_ = nullptr;
    std::unique_ptr<EmbreeScene> own_scene_;
    const OcclusionAnalysis* occlusion_ = nullptr;
    std::unique_ptr<OcclusionAnalysis> own_occlusion_;
};

std::vector<ParamSpec> parameters() {
    return {ParamSpec::integer("samples", 256, 1, std::int64_t(1) << 30, "point pairs per element pair (N)")};
}

}  // namespace

RAD_REGISTER_FORM_FACTORS(ExerciseMonteCarloPairs, "exercise_montecarlo_pairs",
                          "the Monte Carlo point-pairs exercise: F_ij ~ A_j / N sum V cos cos / (pi r^2)", parameters())
