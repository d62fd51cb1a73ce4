// stochastic_southwell: the lecture's stochastic variant of Southwell (progressive
// refinement by rays): each step shoots the element with the most unshot power, by rays
// from it, so that computing its form factors and shooting are one and the same thing
// (Bekaert, Hierarchical and Stochastic Algorithms for Radiosity, PhD thesis 1999, ch. 5;
// Dutre, Bekaert, Bala, Advanced Global Illumination, 2nd ed. 2006, sect. 6.3; Neumann et al.,
// "The stochastic ray method for radiosity", EGWR 1995; Southwell as in southwell.cpp).
//
// Shooter i = argmax_i A_i sum_c dB_ic (Southwell's rule on power, as southwell.cpp). Its
// unshot power Phi_i = A_i dB_i leaves by R = `rays` rays (uniform points on A_i, cosine
// directions: ray_shooting.h), and the element j hit receives
//     dB_j += rho_j (Phi_i / R) / A_j,   B_j += the same       estimates rho_j F_ji dB_i
// (hits_j / R estimates F_ij, and F_ij A_i / A_j = F_ji), then dB_i = 0. No row of F is
// stored: each shot draws its own rays, so an element shot twice gets two independent estimates.
//
// Residual: the relative unshot power sum_i A_i sum_c |dB_ic| / sum A E, as southwell.cpp
// (here of the estimated dB). Standard error: the per-ray variance of every shot's received
// dB (ray_shooting.h), summed over the shots, square-rooted (noise that a shot passes on to
// the elements shooting later is left out, as in stochastic_shooting).
// Parameters: rays (per shot), tolerance, max_iterations (one iteration = one shot), seed.
#include <algorithm>

#include "solvers/ray_shooting.h"
#include "solvers/solver_support.h"

namespace rad {

class StochasticSouthwell final : public Solver {
public:
    explicit StochasticSouthwell(const Params& params)
        : rays_(std::uint64_t(params.integer("rays"))), seed_parameter_(params.integer("seed")) {}

    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::None, .shoots = true,
                                          .error_model = ErrorModel::Stochastic};

    void init(RadiositySystem& system, SolverState& state) override {
        shooter_ = std::make_unique<RayShooter>(system.mesh, sharedRays(system, own_scene_));
        seed_ = stochasticSeed(system.run(), seed_parameter_);
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity.push_back(system.emission(i));
        state.unshot = state.radiosity;  // dB = E
        variance_.assign(system.size(), Rgb(0.0));
        step_ = 0;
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
        const Rgb phi = state.unshot[shooter] * system.area(shooter);  // Phi_i = A_i dB_i
        state.unshot[shooter] = Rgb(0.0);
        shooter_->shootFrom(shooter, phi, rays_, seed_, stepStream(4, step_++), system.run(), batch_);
        for (std::size_t j = 0; j < n; ++j) {
            if (batch_.received[j] == Rgb(0.0)) continue;
            state.unshot[j] += batch_.received[j];     // rho_j F_ji dB_i, F_ji by rays
            state.radiosity[j] += batch_.received[j];
            variance_[j] += batch_.variance(j);
        }
        state.last_element = long(shooter);
        measure(system, state);
    }

    nlohmann::json statistics() const override { return rayStatistics(shooter_.get()); }

private:
    void measure(RadiositySystem& system, SolverState& state) const {
        state.residual_norm = relativeNorm(system, state.unshot);
        state.unshot_power = power(system, state.unshot);
        state.standard_error = standardErrors(variance_);
    }

    std::uint64_t rays_;
    std::int64_t seed_parameter_;
    std::uint64_t seed_ = 1, step_ = 0;
    std::unique_ptr<EmbreeScene> own_scene_;
    std::unique_ptr<RayShooter> shooter_;
    RayBatch batch_;
    std::vector<Rgb> variance_;
};

}  // namespace rad

RAD_REGISTER_SOLVER(rad::StochasticSouthwell, "stochastic_southwell",
                    "Southwell by rays: the element with the most unshot power shoots it by rays, no F stored",
                    rad::stochasticSolverParams(4096, 1e-3, 1000000, "rays per shot"))
