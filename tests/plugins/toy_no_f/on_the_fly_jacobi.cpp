// on_the_fly_jacobi: a toy method that stores no form-factor matrix (issue 11: the seams of a
// pipeline that does not assume a dense F). Jacobi, B'_i = E_i + rho_i sum_j F_ij B_j, where each
// row F_i* is made during the sweep from the exact unoccluded polygon-to-polygon form factor
// (core/form_factor_math.h) and forgotten: its traits say FormFactorAccess::None, so the driver
// hands it no matrix and the sandbox builds none. Unoccluded: the Cornell box's blocks cast no
// shadows here; it is a toy for the plumbing, not a method to use.
//
// Built twice (CMakeLists.txt): TOY_VERSION 1 and 2 differ only in their summary and in the
// statistics they report ({"toy_version": N}), so that a test can tell which one ran.
//
// Parameters: tolerance, max_iterations (rad::iterativeSolverParams).
#include "core/form_factor_math.h"
#include "core/plugin.h"
#include "solvers/solver_support.h"

#ifndef TOY_VERSION
#define TOY_VERSION 1
#endif
#define TOY_STRING_(x) #x
#define TOY_STRING(x) TOY_STRING_(x)

namespace {

class OnTheFlyJacobi final : public rad::Solver {
public:
    static constexpr rad::SolverTraits kTraits{.form_factors = rad::FormFactorAccess::None};
    explicit OnTheFlyJacobi(const rad::Params&) {}

    void init(rad::RadiositySystem& system, rad::SolverState& state) override {
        if (system.matrix) throw rad::NumericalError("on_the_fly_jacobi: was handed a form-factor matrix it did not ask for");
        state.radiosity.assign(system.size(), rad::Rgb(0.0));
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity[i] = system.emission(i);  // B = E
        next_ = sweep(system, state.radiosity);
        measure(system, state);
    }

    void step(rad::RadiositySystem& system, rad::SolverState& state) override {
        state.radiosity = next_;
        next_ = sweep(system, state.radiosity);
        measure(system, state);
        ++sweeps_;
    }

    nlohmann::json statistics() const override {
        return {{"toy_version", TOY_VERSION}, {"sweeps", sweeps_}, {"form_factors_kept", 0}};
    }

private:
    // One Jacobi sweep; F_ij is computed where it is used and not kept.
    static std::vector<rad::Rgb> sweep(const rad::RadiositySystem& system, const std::vector<rad::Rgb>& b) {
        std::vector<rad::Rgb> out(system.size());
        for (std::size_t i = 0; i < system.size(); ++i) {
            rad::Rgb gathered(0.0);
            for (std::size_t j = 0; j < system.size(); ++j) {
                if (j == i) continue;  // a flat element does not see itself
                const double f_ij = rad::exactFormFactor(system.mesh.polygon(i), system.mesh.polygon(j));
                gathered += f_ij * b[j];  // sum_j F_ij B_j
            }
            out[i] = system.emission(i) + system.reflectance(i) * gathered;  // B_i = E_i + rho_i sum_j F_ij B_j
        }
        return out;
    }
    // The residual r = E + rho F B - B is what the next sweep will change.
    void measure(const rad::RadiositySystem& system, rad::SolverState& state) const {
        std::vector<rad::Rgb> r(system.size());
        for (std::size_t i = 0; i < system.size(); ++i) r[i] = next_[i] - state.radiosity[i];
        state.residual_norm = rad::relativeNorm(system, r);
    }

    std::vector<rad::Rgb> next_;
    long sweeps_ = 0;
};

}  // namespace

RAD_PLUGIN()
RAD_REGISTER_SOLVER(OnTheFlyJacobi, "on_the_fly_jacobi",
                    "toy v" TOY_STRING(TOY_VERSION) ": Jacobi with the rows of F made per sweep and never kept",
                    rad::iterativeSolverParams())
