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
//
// overshoot = w (over-relaxation; Feda & Purgathofer, "Accelerating radiosity by overshooting",
// EGWR 1992; Gortler, Cohen & Slusallek, "Radiosity and relaxation methods", 1993): a shot sends
// (1 + w) dB_i instead of dB_i, i.e. the shot solution S = B - dB moves by S_i += (1 + w) r_i:
//   for every j:  dB_j += rho_j F_ji (1 + w) dB_i,   B_j += the same,   then  dB_i = -w dB_i
// so dB is still exactly the residual of S (the bookkeeping stays exact), and dB_i < 0 means
// the shooter sent light it does not have; it is shot back later (the shooter is picked by
// A_i sum_c |dB_ic|). w = 0 is plain Southwell; w > 0 sends ahead the light that
// interreflection would bring back. Measured on the Cornell box (344 elements, hemicube 64, to
// 1e-6; tests/test_southwell_options.cpp): w = 0.1 takes 0.63x the shots, 0.2 0.76x, 0.3 as
// many, 0.5 1.7x (too much light sent ahead has to be shot back).
//
// ambient = true (Cohen, Chen, Wallace & Greenberg 1988, sect. 4): early shots leave the room
// dark; the unshot power, spread evenly and interreflected, estimates the light still to come:
//   rho_avg = sum_j A_j rho_j / sum_j A_j,   R = 1 / (1 - rho_avg)
//   B_amb   = R sum_j A_j dB_j / sum_j A_j          (per channel)
// and the DISPLAY shows B_i + rho_i B_amb (SolverState::display_radiosity). It never enters B
// nor the residual: the solution and the iteration are those of plain Southwell, and
// B_amb -> 0 as dB -> 0, so the display meets B at convergence.
//
// A live edit (SolverTraits::incremental; Driver::editSurface, moveSurface): the driver adds the
// change of the residual to dB and B, and the shooting goes on from there (dB may be negative:
// the light an element had that it no longer should, shot as negative light).
// Parameters: tolerance, max_iterations (one iteration = one shot), rows_ahead, overshoot, ambient.
#include <algorithm>
#include <cmath>

#include "solvers/solver_support.h"

namespace rad {

class Southwell final : public Solver {
public:
    explicit Southwell(const Params& params)
        : rows_ahead_(std::size_t(params.integer("rows_ahead"))), overshoot_(params.real("overshoot")),
          ambient_(params.boolean("ambient")) {}

    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::RowsOnDemand, .shoots = true,
                                          .incremental = true};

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
        // The shooter: argmax_i A_i sum_c |dB_ic| (dB < 0 after an overshoot or an edit).
        std::size_t shooter = 0;
        double most = -1.0;
        for (std::size_t i = 0; i < n; ++i) {
            const double unshot_power = absolutePower(system, state, i);
            if (unshot_power > most) { most = unshot_power; shooter = i; }
        }
        if (!system.formFactors().hasRow(shooter)) computeRowsAhead(system, state, shooter);
        const std::span<const double> row = system.formFactors().row(shooter);
        const Rgb shot = (1.0 + overshoot_) * state.unshot[shooter];  // (1 + w) dB_i
        const double area_i = system.area(shooter);
        state.unshot[shooter] -= shot;                                 // dB_i - (1 + w) dB_i = -w dB_i
        for (std::size_t j = 0; j < n; ++j) {
            if (row[j] == 0.0) continue;
            const Rgb received = system.reflectance(j) * (row[j] * area_i / system.area(j)) * shot;  // rho_j F_ji dB_i
            state.unshot[j] += received;
            state.radiosity[j] += received;
        }
        state.last_element = long(shooter);
        measure(system, state);
    }

    // The shooter's row and those of the next shooters (most unshot power first), in parallel.
    void computeRowsAhead(RadiositySystem& system, const SolverState& state, std::size_t shooter) const {
        const std::size_t ahead = rows_ahead_ + 1;
        std::vector<std::pair<double, std::size_t>> candidates;
        for (std::size_t i = 0; i < system.size(); ++i) {
            if (i == shooter || system.formFactors().hasRow(i)) continue;
            const double unshot_power = absolutePower(system, state, i);
            if (unshot_power > 0.0) candidates.emplace_back(unshot_power, i);
        }
        const std::size_t take = std::min(ahead - 1, candidates.size());
        std::partial_sort(candidates.begin(), candidates.begin() + long(take), candidates.end(),
                          [](const auto& a, const auto& b) { return a.first > b.first; });
        std::vector<std::size_t> rows{shooter};
        for (std::size_t k = 0; k < take; ++k) rows.push_back(candidates[k].second);
        system.formFactors().computeRows(rows);
    }

    // After a live edit the driver has added the residual's change to dB and B.
    void resume(RadiositySystem& system, SolverState& state) override { measure(system, state); }

private:
    // A_i sum_c |dB_ic|: how much a shot from i moves.
    static double absolutePower(const RadiositySystem& system, const SolverState& state, std::size_t i) {
        const Rgb& d = state.unshot[i];
        return system.area(i) * (std::abs(d.r) + std::abs(d.g) + std::abs(d.b));
    }

    void measure(RadiositySystem& system, SolverState& state) const {
        state.residual_norm = relativeNorm(system, state.unshot);
        state.unshot_power = power(system, state.unshot);
        if (ambient_) showAmbient(system, state);
    }

    // The display B_i + rho_i B_amb (Cohen et al. 1988); B itself is left alone.
    static void showAmbient(const RadiositySystem& system, SolverState& state) {
        Rgb rho_area(0.0), unshot_area(0.0);
        double total_area = 0.0;
        for (std::size_t j = 0; j < system.size(); ++j) {
            rho_area += system.area(j) * system.reflectance(j);
            unshot_area += system.area(j) * state.unshot[j];
            total_area += system.area(j);
        }
        const Rgb rho_avg = rho_area / total_area;                            // sum A_j rho_j / sum A_j
        const Rgb interreflection = 1.0 / glm::max(Rgb(1.0) - rho_avg, Rgb(1e-12));  // R = 1 / (1 - rho_avg)
        const Rgb ambient = interreflection * unshot_area / total_area;       // B_amb = R sum A_j dB_j / sum A_j
        state.display_radiosity.resize(system.size());
        for (std::size_t i = 0; i < system.size(); ++i)
            state.display_radiosity[i] = state.radiosity[i] + system.reflectance(i) * ambient;  // B_i + rho_i B_amb
    }

    std::size_t rows_ahead_;
    double overshoot_;
    bool ambient_;
};

std::vector<ParamSpec> southwellParams() {
    auto specs = iterativeSolverParams();
    specs.push_back(ParamSpec::integer("rows_ahead", 16, 0, 1 << 20,
                                       "rows of the next shooters computed in parallel with a missing row (0: only "
                                       "the rows shot)"));
    specs.push_back(ParamSpec::real("overshoot", 0.0, 0.0, 1.0,
                                    "over-relaxation w: a shot sends (1 + w) dB_i and leaves dB_i = -w dB_i (0: plain "
                                    "Southwell)"));
    specs.push_back(ParamSpec::boolean("ambient", false,
                                       "display B + rho B_amb, the ambient estimate of the unshot light (display "
                                       "only: B and the residual are unchanged)"));
    return specs;
}

}  // namespace rad

RAD_REGISTER_SOLVER(rad::Southwell, "southwell",
                    "progressive shooting of the element with the most unshot power",
                    rad::southwellParams())
