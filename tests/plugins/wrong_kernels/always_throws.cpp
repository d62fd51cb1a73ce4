// A solver whose every step throws (say, an index checked with at()): no property can be judged,
// so none may pass; "converges" and "no NaN" must say that nothing ran.
#include <stdexcept>

#include "student_jacobi.h"

RAD_PLUGIN()

namespace {
class AlwaysThrows final : public StudentJacobi {
public:
    using StudentJacobi::StudentJacobi;

protected:
    Rgb update(RadiositySystem&, std::size_t i, const std::vector<Rgb>& previous) override {
        return previous.at(i + previous.size());  // out of range: wrong
    }
};
}  // namespace

RAD_REGISTER_SOLVER(AlwaysThrows, "always_throws", "wrong: every step throws", studentParams())
