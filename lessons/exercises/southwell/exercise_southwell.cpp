// exercise_southwell: progressive radiosity, shooting the element with the most unshot power
// (lecture, section 6; the exercise sheet: sheet.md, sheet.cs.md).
//
//   pick i with the largest A_i sum_c |dB_ic|;  for every j:  B_j += rho_j F_ji dB_i,
//   dB_j += rho_j F_ji dB_i;  then dB_i = 0,    with F_ji = A_i F_ij / A_j (reciprocity)
//
// Each step needs only the shooter's row F_i*, computed when it first shoots. The unshot
// radiosity dB is exactly the residual E + rho F S - S of the shot solution S = B - dB.
// Parameters: tolerance (the driver stops when the residual is below it), max_iterations.
// Reference: Cohen, Chen, Wallace & Greenberg, "A progressive refinement approach to fast
// radiosity image generation", SIGGRAPH 1988; the solution is the sandbox's `southwell`
// (kernels/solvers/southwell.cpp).
//
// Write the lines between `>>> your lines` and `<<< your lines`, then build and grade:
//   cmake --build BUILD && radiosity --plugin BUILD/exercise_southwell.so check solver:exercise_southwell
#include <cmath>
#include <span>
#include <vector>

#include "core/plugin.h"
#include "solvers/solver_support.h"

RAD_PLUGIN()  // the plug-in interface version this file is compiled against

namespace {

using namespace rad;

class ExerciseSouthwell final : public Solver {
public:
    // A shooter asks for the rows it shoots, one per step; it keeps an unshot radiosity dB.
    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::RowsOnDemand, .shoots = true};
    explicit ExerciseSouthwell(const Params& params) { (void)params; }

    // Iteration 0: B = E and dB = E (nothing shot yet).
    void init(RadiositySystem& system, SolverState& state) override {
        state.radiosity.clear();
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity.push_back(system.emission(i));
        state.unshot = state.radiosity;
        report(system, state);
    }

    // One shot: the element with the most unshot power sends it to every element.
    void step(RadiositySystem& system, SolverState& state) override {
        const std::size_t n = system.size();
        std::size_t i = 0;
        double most = -1.0;
        for (std::size_t k = 0; k < n; ++k) {
            const Rgb& d = state.unshot[k];
            const double unshot_power = system.area(k) * (std::abs(d.r) + std::abs(d.g) + std::abs(d.b));
            if (unshot_power > most) most = unshot_power, i = k;
        }
        const std::span<const double> row = system.formFactors().row(i);  // row[j] = F_ij
        const Rgb shot = state.unshot[i];                                  // dB_i
        state.unshot[i] = Rgb(0.0);                                        // i has shot all it had
        // >>> your lines: for every j, B_j and dB_j += rho_j F_ji dB_i with F_ji = A_i F_ij / A_j
        // <<< your lines
        (void)row, (void)shot;
        state.last_element = long(i);
        report(system, state);
    }

private:
    // The residual of the shot solution is dB: its norm, and the unshot power, for the driver.
    static void report(RadiositySystem& system, SolverState& state) {
        state.residual_norm = relativeNorm(system, state.unshot);
        state.unshot_power = power(system, state.unshot);
    }
};

std::vector<ParamSpec> parameters() {
    return {ParamSpec::real("tolerance", 1e-6, 0.0, 1.0, "stop when the relative residual (unshot) is below this"),
            ParamSpec::integer("max_iterations", 1000000, 1, 1000000000, "stop after this many shots")};
}

}  // namespace

RAD_REGISTER_SOLVER(ExerciseSouthwell, "exercise_southwell", "the Southwell exercise: shoot the most unshot power",
                    parameters())
