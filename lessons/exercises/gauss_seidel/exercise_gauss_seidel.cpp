// exercise_gauss_seidel: the Gauss-Seidel iteration, gathering with the newest values
// (lecture, section 6; the exercise sheet: sheet.md, sheet.cs.md).
//
//   B_i <- E_i + rho_i * sum_j F_ij B_j      for i = 0, 1, ..., N-1, in place
//
// Element i gathers from the values this sweep has already updated (j < i) and from the
// previous sweep's (j > i); in a closed room it needs about half the sweeps of Jacobi.
// Parameters: tolerance (the driver stops when the residual is below it), max_iterations.
// Reference: Cohen & Wallace, Radiosity and Realistic Image Synthesis, section 5.3; the
// solution is the sandbox's `gauss_seidel` (kernels/solvers/gauss_seidel.cpp).
//
// Write the lines between `>>> your lines` and `<<< your lines`, then build and grade:
//   cmake --build BUILD && radiosity --plugin BUILD/exercise_gauss_seidel.so check solver:exercise_gauss_seidel
#include <span>
#include <vector>

#include "core/plugin.h"
#include "solvers/solver_support.h"

RAD_PLUGIN()  // the plug-in interface version this file is compiled against

namespace {

using namespace rad;

class ExerciseGaussSeidel final : public Solver {
public:
    // A gathering solver reads every row of F: the driver computes them all before the solve.
    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::AllRows};
    explicit ExerciseGaussSeidel(const Params& params) { (void)params; }

    // Iteration 0: B = E, and its residual.
    void init(RadiositySystem& system, SolverState& state) override {
        state.radiosity.clear();
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity.push_back(system.emission(i));
        computeResidual(system, state);                          // r = E + rho F B - B
        state.residual_norm = relativeNorm(system, state.residual);
    }

    // One sweep: every element in turn gathers from the newest values, B itself.
    void step(RadiositySystem& system, SolverState& state) override {
        FormFactorMatrix& F = system.formFactors();
        const std::size_t n = system.size();
        std::vector<Rgb>& B = state.radiosity;                   // updated in place
        for (std::size_t i = 0; i < n; ++i) {
            const std::span<const double> row = F.row(i);        // row[j] = F_ij
            Rgb gathered(0.0);                                   // sum_j F_ij B_j
            const Rgb& E = system.emission(i);                   // E_i
            const Rgb& rho = system.reflectance(i);              // rho_i (one value per channel)
            // >>> your lines: the gathered radiosity from the newest B, then B_i
            // <<< your lines
            (void)row, (void)gathered, (void)E, (void)rho;
        }
        computeResidual(system, state);                          // r = E + rho F B - B, for the driver
        state.residual_norm = relativeNorm(system, state.residual);
    }
};

std::vector<ParamSpec> parameters() {
    return {ParamSpec::real("tolerance", 1e-6, 0.0, 1.0, "stop when the relative residual is below this"),
            ParamSpec::integer("max_iterations", 100000, 1, 1000000000, "stop after this many sweeps")};
}

}  // namespace

RAD_REGISTER_SOLVER(ExerciseGaussSeidel, "exercise_gauss_seidel", "the Gauss-Seidel exercise: B_i <- E_i + rho_i sum_j F_ij B_j in place",
                    parameters())
