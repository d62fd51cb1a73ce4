// Sums each gather in parallel: one partial sum per chunk of the row, as many chunks as the run
// has threads, added up as the chunks finish. Floating-point addition is not associative, so B
// depends on the thread count (and, with more chunks than threads, on which finishes first).
#include <mutex>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "student_jacobi.h"

RAD_PLUGIN()

namespace {
class RacySum final : public StudentJacobi {
public:
    using StudentJacobi::StudentJacobi;

protected:
    Rgb update(RadiositySystem& system, std::size_t i, const std::vector<Rgb>& previous) override {
        const std::span<const double> row = system.formFactors().row(i);
        const std::size_t n = previous.size(), chunks = std::size_t(tbb::this_task_arena::max_concurrency());
        Rgb gathered(0.0);
        std::mutex adding;
        tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
            Rgb part(0.0);
            for (std::size_t j = c * n / chunks; j < (c + 1) * n / chunks; ++j) part += row[j] * previous[j];
            const std::lock_guard lock(adding);
            gathered += part;  // in the order the chunks finish: wrong
        });
        return system.emission(i) + system.reflectance(i) * gathered;
    }
};
}  // namespace

RAD_REGISTER_SOLVER(RacySum, "racy_sum", "wrong: a gather summed in thread-dependent order", studentParams())
