// The solver starter's Jacobi sweep (radiosity new-kernel solver), filled in, with the lines a
// student gets wrong as hooks: update() is B_i^(k+1) (correct here: E_i + rho_i sum_j F_ij B_j^(k)),
// residual() what the sweep reports (correct: E + rho F B - B of the new B, computed after the
// sweep). Each wrong solver of this folder derives from it and gets one of them wrong.
#pragma once

#include <span>
#include <vector>

#include "core/plugin.h"
#include "solvers/solver_support.h"

namespace {

using namespace rad;

class StudentJacobi : public Solver {
public:
    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::AllRows};
    explicit StudentJacobi(const Params&) {}

    void init(RadiositySystem& system, SolverState& state) override {
        state.radiosity.clear();
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity.push_back(system.emission(i));
        computeResidual(system, state);
        state.residual_norm = relativeNorm(system, state.residual);
    }

    void step(RadiositySystem& system, SolverState& state) override {
        const std::vector<Rgb> previous = state.radiosity;  // B^(k)
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity[i] = update(system, i, previous);
        residual(system, state, previous);
    }

protected:
    // sum_j F_ij B_j^(k)
    static Rgb gather(RadiositySystem& system, std::size_t i, const std::vector<Rgb>& previous) {
        const std::span<const double> row = system.formFactors().row(i);
        Rgb gathered(0.0);
        for (std::size_t j = 0; j < previous.size(); ++j) gathered += row[j] * previous[j];
        return gathered;
    }
    // B_i^(k+1) = E_i + rho_i sum_j F_ij B_j^(k)
    virtual Rgb update(RadiositySystem& system, std::size_t i, const std::vector<Rgb>& previous) {
        return system.emission(i) + system.reflectance(i) * gather(system, i, previous);
    }
    // r = E + rho F B - B of the B just computed
    virtual void residual(RadiositySystem& system, SolverState& state, const std::vector<Rgb>& previous) {
        (void)previous;
        computeResidual(system, state);
        state.residual_norm = relativeNorm(system, state.residual);
    }
};

// The parameters every solver here has: the check sets both.
inline std::vector<ParamSpec> studentParams() {
    return {ParamSpec::real("tolerance", 1e-6, 0.0, 1.0, "stop when the relative residual is below this"),
            ParamSpec::integer("max_iterations", 100000, 1, 1000000000, "stop after this many sweeps")};
}

}  // namespace
