// auto: the form factors the scene calls for (issue 6: simulate only the effects a scene
// needs). Each pair of elements gets the cheapest exact-enough method the scene allows:
//   - a pair that no third surface can come between (core/occlusion.h, a conservative
//     test on the input polygons): `exact`, the unoccluded value to 1e-6;
//   - a pair that may be blocked: the visibility kernel's value (`hemicube` or
//     `montecarlo` hemisphere rays), which sees occluders.
// A convex room is thus solved with exact form factors only; the Cornell box uses the
// visibility kernel for the rows of elements that have a possible blocker, with the
// unblocked pairs of those rows replaced by exact values. With `--effects all` every
// pair goes through the visibility kernel. It reads the occlusion analysis' pair table
// (traits: OcclusionUse::Pairs), whose row for a polygon is made when the first row of one of
// its elements is computed: a solver that asks for few rows makes few table rows.
// Parameters: visibility (hemicube | montecarlo), resolution (hemicube), samples
// (montecarlo). statistics() reports how many pairs each method computed.
#include <atomic>

#include "core/driver.h"
#include "core/occlusion.h"

namespace rad {

class AutoFormFactors final : public FormFactorKernel {
public:
    static constexpr FormFactorTraits kTraits{.occlusion = OcclusionUse::Pairs};

    explicit AutoFormFactors(const Params& params) {
        const std::string visibility = params.word("visibility");
        const std::string spec = visibility == "hemicube"
                                     ? "hemicube:resolution=" + std::to_string(params.integer("resolution"))
                                     : "montecarlo:strategy=hemisphere,samples=" + std::to_string(params.integer("samples"));
        const auto choice = chooseKernel<FormFactorKernel>(spec, "auto");
        visibility_name_ = choice.spec();
        visibility_ = choice.entry->create(choice.params);
        const auto exact = chooseKernel<FormFactorKernel>("exact", "auto");
        exact_ = exact.entry->create(exact.params);
    }

    void prepare(const Mesh& mesh, const RunContext& context) override {
        mesh_ = &mesh;
        owned_occlusion_.reset();
        if (!context.occlusion) owned_occlusion_ = std::make_unique<OcclusionAnalysis>(mesh);
        occlusion_ = context.occlusion ? context.occlusion : owned_occlusion_.get();
        full_ = context.full_computation;
        exact_->prepare(mesh, context);
        // The visibility kernel only where something may block at all (the scene-level answer).
        any_visibility_ = full_ || occlusion_->sceneLevel(&context).possibly_blocked;
        if (any_visibility_) visibility_->prepare(mesh, context);
    }

    void computeRow(std::size_t i, std::span<double> row, const RunContext& context) const override {
        const int polygon = mesh_->elements[i].polygon;
        // A polygon with at least one possibly blocked partner needs the visibility kernel.
        if (!full_ && (!any_visibility_ || !occlusion_->anyBlockedFrom(polygon))) {
            exact_->computeRow(i, row, context);
            exact_pairs_.fetch_add(row.size(), std::memory_order_relaxed);
            return;
        }
        visibility_->computeRow(i, row, context);
        if (full_) {
            visibility_pairs_.fetch_add(row.size(), std::memory_order_relaxed);
            return;
        }
        // The unblocked pairs of this row: exact values instead.
        std::vector<double> exact(row.size(), 0.0);
        exact_->computeRow(i, exact, context);
        std::size_t replaced = 0;
        for (std::size_t j = 0; j < row.size(); ++j) {
            if (!occlusion_->mayBeBlocked(polygon, mesh_->elements[j].polygon) && j != i) {
                row[j] = exact[j];
                ++replaced;
            }
        }
        exact_pairs_.fetch_add(replaced, std::memory_order_relaxed);
        visibility_pairs_.fetch_add(row.size() - replaced, std::memory_order_relaxed);
    }

    bool accountsForOcclusion() const override { return true; }

    nlohmann::json statistics() const override {
        nlohmann::json out = {{"visibility_kernel", visibility_name_},
                              {"exact_pairs", exact_pairs_.load()},
                              {"visibility_pairs", visibility_pairs_.load()},
                              {"visibility_needed", any_visibility_}};
        if (any_visibility_) out["visibility_statistics"] = visibility_->statistics();
        return out;
    }

private:
    std::unique_ptr<FormFactorKernel> exact_, visibility_;
    std::string visibility_name_;
    const Mesh* mesh_ = nullptr;
    const OcclusionAnalysis* occlusion_ = nullptr;  // the driver's, or owned_occlusion_
    std::unique_ptr<OcclusionAnalysis> owned_occlusion_;
    bool any_visibility_ = false, full_ = false;
    mutable std::atomic<std::size_t> exact_pairs_{0}, visibility_pairs_{0};
};

}  // namespace rad

RAD_REGISTER_FORM_FACTORS(
    rad::AutoFormFactors, "auto", "exact where nothing can block a pair, a visibility kernel where something may",
    {rad::ParamSpec::word("visibility", "hemicube", {"hemicube", "montecarlo"},
                          "kernel for the pairs that may be blocked"),
     rad::ParamSpec::integer("resolution", 128, 8, 4096, "hemicube resolution (visibility=hemicube)"),
     rad::ParamSpec::integer("samples", 1024, 1, 100000000, "rays per element (visibility=montecarlo)")})
