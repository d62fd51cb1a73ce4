// Writes the reflected light as rho_i (rho_i gathered) / rho_i, which is NaN (0 / 0) on a black
// element (rho = 0) and correct everywhere else.
#include "student_jacobi.h"

RAD_PLUGIN()

namespace {
class NanAtBlack final : public StudentJacobi {
public:
    using StudentJacobi::StudentJacobi;

protected:
    Rgb update(RadiositySystem& system, std::size_t i, const std::vector<Rgb>& previous) override {
        const Rgb rho = system.reflectance(i);
        return system.emission(i) + rho * (rho * gather(system, i, previous)) / rho;  // 0 / 0 where rho = 0: wrong
    }
};
}  // namespace

RAD_REGISTER_SOLVER(NanAtBlack, "nan_at_black", "wrong: NaN where rho = 0", studentParams())
