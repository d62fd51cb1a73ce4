// The seams of a pipeline that does not assume a dense F (issue 11, point 1): a method that
// stores no form-factor matrix runs through the driver with no method-specific branch. The toy
// method here is defined in this file only (its registry entry is local, so the conformance
// suites over the registry do not see it): Jacobi whose rows F_i* are computed on the fly from
// the exact polygon-to-polygon form factor at each sweep and never kept.
#include <gtest/gtest.h>

#include "core/form_factor_math.h"
#include "core/services.h"
#include "formfactors/embree_scene.h"
#include "scene_builders.h"
#include "solvers/solver_support.h"

namespace rad {
namespace {

class OnTheFlyJacobi final : public Solver {
public:
    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::None};
    explicit OnTheFlyJacobi(const Params&) {}

    void init(RadiositySystem& system, SolverState& state) override {
        seen_services = system.services != nullptr && system.context != nullptr;
        seen_matrix = system.matrix != nullptr;
        state.radiosity.clear();
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity.push_back(system.emission(i));  // B = E
        measure(system, state, sweep(system, state.radiosity));
    }

    void step(RadiositySystem& system, SolverState& state) override {
        state.radiosity = sweep(system, state.radiosity);
        measure(system, state, sweep(system, state.radiosity));
    }

    static inline bool seen_services = false, seen_matrix = true;

private:
    // One Jacobi sweep, the rows of F made on the fly: B'_i = E_i + rho_i sum_j F_ij B_j.
    static std::vector<Rgb> sweep(const RadiositySystem& system, const std::vector<Rgb>& radiosity) {
        std::vector<Rgb> next(system.size());
        for (std::size_t i = 0; i < system.size(); ++i) {
            Rgb gathered(0.0);
            for (std::size_t j = 0; j < system.size(); ++j)
                if (i != j) gathered += exactFormFactor(system.mesh.polygon(i), system.mesh.polygon(j)) * radiosity[j];
            next[i] = system.emission(i) + system.reflectance(i) * gathered;
        }
        return next;
    }
    // The residual r = E + rho F B - B is the change the next sweep would make.
    static void measure(const RadiositySystem& system, SolverState& state, const std::vector<Rgb>& next) {
        std::vector<Rgb> residual(system.size());
        for (std::size_t i = 0; i < system.size(); ++i) residual[i] = next[i] - state.radiosity[i];
        state.residual_norm = relativeNorm(system, residual);
    }
};

KernelEntry<Solver> toyEntry() {
    return makeKernelEntry<Solver, OnTheFlyJacobi>("on_the_fly_jacobi", "toy: Jacobi with rows computed per sweep, no F kept",
                                                   iterativeSolverParams());
}

TEST(Seams, AMethodThatStoresNoFormFactorsRunsThroughTheDriver) {
    static const KernelEntry<Solver> entry = toyEntry();
    EXPECT_EQ(entry.traits.form_factors, FormFactorAccess::None);  // declared as data, read without constructing
    const Scene room = test::boxRoom(0.5, 1.0, 0.0);
    auto toy = test::makeDriver(room, "uniform:max_edge=0.5", "exact", "jacobi");
    StageChoice<Solver> choice;
    choice.entry = &entry;
    choice.params = resolveParams(entry.params, parseKernelChoice("on_the_fly_jacobi:tolerance=1e-10"), "test");
    toy->setSolver(choice);
    const SolveSummary summary = toy->solve();
    EXPECT_TRUE(summary.converged);
    EXPECT_EQ(toy->builtFormFactors(), nullptr);  // no matrix was made for it
    EXPECT_TRUE(OnTheFlyJacobi::seen_services);
    EXPECT_FALSE(OnTheFlyJacobi::seen_matrix);

    // Its answer is the direct solver's on the same mesh with the stored exact F.
    auto direct = test::makeDriver(room, "uniform:max_edge=0.5", "exact", "direct");
    direct->solve();
    const auto& b_toy = toy->latest()->radiosity;
    const auto& b_direct = direct->latest()->radiosity;
    ASSERT_EQ(b_toy.size(), b_direct.size());
    for (std::size_t i = 0; i < b_toy.size(); ++i) EXPECT_LT(glm::length(b_toy[i] - b_direct[i]), 1e-8 * glm::length(b_direct[i])) << i;

    // The memory check follows what the method stores: 400k elements would need 1.3 TB of dense
    // F for jacobi, nothing for the toy; only the mesh itself is budgeted.
    DriverOptions options;
    options.memory_budget_bytes = 1e9;
    auto big_dense = test::makeDriver(room, "uniform:max_edge=0.0016", "exact", "jacobi", options);
    EXPECT_THROW(big_dense->checkPredictedSize(true), UserError);
    auto big_toy = test::makeDriver(room, "uniform:max_edge=0.0016", "exact", "jacobi", options);
    big_toy->setSolver(choice);
    EXPECT_NO_THROW(big_toy->checkPredictedSize(true));
}

TEST(Seams, ServicesBuildOneEmbreeSceneOnFirstUseAndShareIt) {
    const Scene room = test::boxRoom(0.5, 1.0, 0.0);
    auto driver = test::makeDriver(room, "uniform:max_edge=0.5", "montecarlo:samples=64", "jacobi");
    SceneServices& services = driver->services();
    EXPECT_FALSE(services.hasRays());
    driver->formFactors();  // montecarlo's prepare() asks the services for the rays
    EXPECT_TRUE(services.hasRays());
    const EmbreeScene* first = &services.rays();
    EXPECT_EQ(first, &services.rays());
    EXPECT_EQ(first->primitiveCount(), driver->mesh().size());  // quads: one primitive per element
}

}  // namespace
}  // namespace rad
