// gauss_seidel: gathering with the values already updated in this sweep (lecture, 6).
//
//   B_i <- E_i + rho_i * sum_j F_ij B_j      for i = 0, 1, ..., N-1, in place
//
// Parameters: tolerance, max_iterations, step = sweep (every element per iteration) or
// row (one element per iteration: the lecture's figure at iterations 1, 2, 24, 100).
// Converges for the same reason as Jacobi, in about half as many sweeps
// (Cohen & Wallace, Radiosity and Realistic Image Synthesis, 5.3.2).
#include <algorithm>

#include "solvers/solver_support.h"

namespace rad {

class GaussSeidel final : public Solver {
public:
    // Gathers over every row; after a refinement it starts from the parents' values.
    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::AllRows, .warm_start = true};
    explicit GaussSeidel(const Params& params) : by_row_(params.word("step") == "row") {}

    void init(RadiositySystem& system, SolverState& state) override {
        startIteration(system, state);
        current_.assign(state.radiosity);
        next_row_ = 0;
    }

    void step(RadiositySystem& system, SolverState& state) override {
        const std::size_t n = system.size();
        if (by_row_) {
            const std::size_t i = next_row_;
            const Rgb updated = system.emission(i) + system.reflectance(i) * gather(system, i, current_);
            updateResidual(system, state, i, updated - state.radiosity[i]);
            state.radiosity[i] = updated;
            current_.set(i, updated);
            state.last_element = long(i);
            next_row_ = (next_row_ + 1) % n;
        } else {
            // Rows in blocks of kGatherRows, gathered together with B as it is at the block's
            // start; then row by row, each row adds what the block's earlier rows changed:
            //   sum_j F_ij B_j = (gathered) + sum_{m < i in the block} F_im (B_m^new - B_m^old)
            // which is exactly the in-place sweep, at the speed of one pass over F.
            for (std::size_t first = 0; first < n; first += kGatherRows) {
                const std::size_t count = std::min(kGatherRows, n - first);
                Rgb gathered[kGatherRows], before[kGatherRows];
                gatherRows(system, first, count, current_, gathered);
                for (std::size_t k = 0; k < count; ++k) {
                    const std::size_t i = first + k;
                    before[k] = state.radiosity[i];
                    if (gathers(system, i)) {
                        const std::span<const double> row = system.formFactors().row(i);
                        for (std::size_t m = 0; m < k; ++m)
                            gathered[k] += row[first + m] * (state.radiosity[first + m] - before[m]);
                    }
                    state.radiosity[i] = system.emission(i) + system.reflectance(i) * gathered[k];  // B_i <- E_i + rho_i sum_j F_ij B_j
                    current_.set(i, state.radiosity[i]);
                }
            }
            computeResidual(system, state);  // one more product F B, for an exact residual
        }
        state.residual_norm = relativeNorm(system, state.residual);
    }

private:
    bool by_row_;
    std::size_t next_row_ = 0;
    ChannelArrays current_;  // B, updated in place
};

}  // namespace rad

RAD_REGISTER_SOLVER(rad::GaussSeidel, "gauss_seidel",
                    "gathering in place, B_i <- E_i + rho_i sum_j F_ij B_j", rad::gatheringSolverParams())
