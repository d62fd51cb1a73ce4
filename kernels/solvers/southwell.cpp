// southwell: progressive radiosity, shooting (lecture, section 6; Cohen, Chen, Wallace &
// Greenberg, "A progressive refinement approach", SIGGRAPH 1988).
//
// Each step shoots the element i with the most unshot power A_i * sum_c dB_ic:
//   for every j:  dB_j += rho_j F_ji dB_i,   B_j += the same,   with F_ji = F_ij A_i / A_j
//   then          dB_i  = 0
// Only row i of F is needed (columns come by reciprocity), so rows are computed on demand.
// When the shooter's row is missing, it is computed together with the rows of the next
// shooters (the `rows_ahead` elements with the most unshot power whose rows are missing), in
// parallel: on demand still, but on every core. rows_ahead = 0 computes exactly the rows shot.
//
// Why power and not the lecture's argmax dB: what a shot moves is energy, A_i dB_i. A tiny
// element with a large dB holds little energy; shooting it first wastes a step (and an
// N-long row) while a large, dimmer wall holds more. Picking by power is Southwell's rule
// for the area-weighted residual, and it makes the reported residual fall fastest.
//
// Residual: the unshot radiosity dB is exactly the residual E + rho F S - S of the shot
// solution S = B - dB, so its norm sum_i A_i sum_c |dB_ic| / sum A E costs O(N) per step.
// Parameters: tolerance, max_iterations (one iteration = one shot), rows_ahead.
#include <algorithm>

#include "solvers/solver_support.h"

namespace rad {

class Southwell final : public Solver {
public:
    explicit Southwell(const Params& params) : rows_ahead_(std::size_t(params.integer("rows_ahead"))) {}

    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::RowsOnDemand, .shoots = true};

    // A cold start (B = dB = E; traits: no warm_start): a warm start's unshot radiosity would be its residual,
    // which needs every row of F.
    void init(RadiositySystem& system, SolverState& state) override {
        state.radiosity.clear();
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity.push_back(system.emission(i));
        state.unshot = state.radiosity;  // dB = E: nothing is shot yet
        measure(system, state);
    }

    void step(RadiositySystem& system, SolverState& state) override {
        const std::size_t n = system.size();
        // The shooter: argmax_i A_i sum_c dB_ic.
        std::size_t shooter = 0;
        double most = -1.0;
        for (std::size_t i = 0; i < n; ++i) {
            const Rgb& d = state.unshot[i];
            const double unshot_power = system.area(i) * (d.r + d.g + d.b);
            if (unshot_power > most) { most = unshot_power; shooter = i; }
        }
        if (!system.formFactors().hasRow(shooter)) computeRowsAhead(system, state, shooter);
        const std::span<const double> row = system.formFactors().row(shooter);
        const Rgb shot = state.unshot[shooter];
        const double area_i = system.area(shooter);
        state.unshot[shooter] = Rgb(0.0);
        for (std::size_t j = 0; j < n; ++j) {
            if (row[j] == 0.0) continue;
            const Rgb received = system.reflectance(j) * (row[j] * area_i / system.area(j)) * shot;  // rho_j F_ji dB_i
            state.unshot[j] += received;
            state.radiosity[j] += received;
        }
        state.last_element = long(shooter);
        measure(system, state);
    }

private:
    // The shooter's row and those of the next shooters (most unshot power first), in parallel.
    void computeRowsAhead(RadiositySystem& system, const SolverState& state, std::size_t shooter) const {
        const std::size_t ahead = rows_ahead_ + 1;
        std::vector<std::pair<double, std::size_t>> candidates;
        for (std::size_t i = 0; i < system.size(); ++i) {
            if (i == shooter || system.formFactors().hasRow(i)) continue;
            const Rgb& d = state.unshot[i];
            const double unshot_power = system.area(i) * (d.r + d.g + d.b);
            if (unshot_power > 0.0) candidates.emplace_back(unshot_power, i);
        }
        const std::size_t take = std::min(ahead - 1, candidates.size());
        std::partial_sort(candidates.begin(), candidates.begin() + long(take), candidates.end(),
                          [](const auto& a, const auto& b) { return a.first > b.first; });
        std::vector<std::size_t> rows{shooter};
        for (std::size_t k = 0; k < take; ++k) rows.push_back(candidates[k].second);
        system.formFactors().computeRows(rows);
    }

    static void measure(RadiositySystem& system, SolverState& state) {
        state.residual_norm = relativeNorm(system, state.unshot);
        state.unshot_power = power(system, state.unshot);
    }

    std::size_t rows_ahead_;
};

std::vector<ParamSpec> southwellParams() {
    auto specs = iterativeSolverParams();
    specs.push_back(ParamSpec::integer("rows_ahead", 16, 0, 1 << 20,
                                       "rows of the next shooters computed in parallel with a missing row (0: only "
                                       "the rows shot)"));
    return specs;
}

}  // namespace rad

RAD_REGISTER_SOLVER(rad::Southwell, "southwell",
                    "progressive shooting of the element with the most unshot power",
                    rad::southwellParams())
