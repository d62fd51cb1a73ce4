// jacobi: gathering with the previous sweep's values (lecture, section 6).
//
//   B_i^(k+1) = E_i + rho_i * sum_j F_ij B_j^(k)      for every element i
//
// Parameters: tolerance, max_iterations, step = sweep (every element per iteration) or
// row (one element per iteration, cycling i = 0, 1, ..., N-1; the values gathered are
// those of the previous complete sweep).
// Converges because the spectral radius of diag(rho) F is at most max rho < 1; needs about
// ln(tol) / ln(rho) sweeps (Cohen & Wallace, Radiosity and Realistic Image Synthesis, 5.3).
#include "solvers/solver_support.h"

namespace rad {

class Jacobi final : public Solver {
public:
    // Gathers over every row; after a refinement it starts from the parents' values.
    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::AllRows, .warm_start = true};
    explicit Jacobi(const Params& params) : by_row_(params.word("step") == "row") {}

    void init(RadiositySystem& system, SolverState& state) override {
        startIteration(system, state);
        previous_.assign(state.radiosity);
        next_row_ = 0;
    }

    void step(RadiositySystem& system, SolverState& state) override {
        const std::size_t n = system.size();
        if (by_row_) {
            if (next_row_ == 0) previous_.assign(state.radiosity);  // a new sweep starts
            const std::size_t i = next_row_;
            const Rgb updated = system.emission(i) + system.reflectance(i) * gather(system, i, previous_);
            updateResidual(system, state, i, updated - state.radiosity[i]);
            state.radiosity[i] = updated;
            state.last_element = long(i);
            next_row_ = (next_row_ + 1) % n;
        } else {
            previous_.assign(state.radiosity);
            // Rows are independent: gather them in parallel.
            gatherEveryRow(system, previous_, [&](std::size_t i, const Rgb& gathered) {
                state.radiosity[i] = system.emission(i) + system.reflectance(i) * gathered;  // B_i = E_i + rho_i sum_j F_ij B_j
            });
            computeResidual(system, state);  // one more product F B, for an exact residual
        }
        state.residual_norm = relativeNorm(system, state.residual);
    }

private:
    bool by_row_;
    ChannelArrays previous_;  // B^(k)
    std::size_t next_row_ = 0;
};

}  // namespace rad

RAD_REGISTER_SOLVER(rad::Jacobi, "jacobi", "gathering, B^(k+1) = E + rho F B^(k)",
                    rad::gatheringSolverParams())
