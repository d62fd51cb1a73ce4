// Gathers column i of F (F_ji) where B_i needs row i (F_ij): B_i = E_i + rho_i sum_j F_ji B_j.
// Equal where the elements' areas are (A_i F_ij = A_j F_ji); the check must name the transpose.
#include "student_jacobi.h"

RAD_PLUGIN()

namespace {
class TransposedF final : public StudentJacobi {
public:
    using StudentJacobi::StudentJacobi;

protected:
    Rgb update(RadiositySystem& system, std::size_t i, const std::vector<Rgb>& previous) override {
        Rgb gathered(0.0);
        for (std::size_t j = 0; j < previous.size(); ++j) gathered += system.formFactors().row(j)[i] * previous[j];  // F_ji: wrong
        return system.emission(i) + system.reflectance(i) * gathered;
    }
};
}  // namespace

RAD_REGISTER_SOLVER(TransposedF, "transposed_f", "wrong: gathers F_ji", studentParams())
