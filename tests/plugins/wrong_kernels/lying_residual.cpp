// Reports the residual of the previous sweep's B, not of the B it returns (computed before the
// sweep instead of after): the driver stops one sweep late or early, on a number that is not B's.
#include "student_jacobi.h"

RAD_PLUGIN()

namespace {
class LyingResidual final : public StudentJacobi {
public:
    using StudentJacobi::StudentJacobi;

protected:
    void residual(RadiositySystem& system, SolverState& state, const std::vector<Rgb>& previous) override {
        const std::vector<Rgb> current = state.radiosity;
        state.radiosity = previous;  // the residual of B^(k): wrong
        computeResidual(system, state);
        state.residual_norm = relativeNorm(system, state.residual);
        state.radiosity = current;
    }
};
}  // namespace

RAD_REGISTER_SOLVER(LyingResidual, "lying_residual", "wrong: the previous sweep's residual", studentParams())
