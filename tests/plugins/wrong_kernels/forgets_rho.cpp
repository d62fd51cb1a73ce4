// Forgets rho: B_i = E_i + sum_j F_ij B_j, which grows without bound in a closed room.
#include "student_jacobi.h"

RAD_PLUGIN()

namespace {
class ForgetsRho final : public StudentJacobi {
public:
    using StudentJacobi::StudentJacobi;

protected:
    Rgb update(RadiositySystem& system, std::size_t i, const std::vector<Rgb>& previous) override {
        return system.emission(i) + gather(system, i, previous);  // rho forgotten: wrong
    }
};
}  // namespace

RAD_REGISTER_SOLVER(ForgetsRho, "forgets_rho", "wrong: B = E + F B", studentParams())
