// stochastic_shooting: incremental stochastic shooting, "stochastic progressive radiosity"
// (P. Bekaert, Hierarchical and Stochastic Algorithms for Radiosity, PhD thesis, KU Leuven
// 1999, ch. 5; Dutre, Bekaert, Bala, Advanced Global Illumination, 2nd ed. 2006, sect. 6.3;
// L. Neumann et al., "The stochastic ray method for radiosity", EGWR 1995).
//
// Southwell shoots one element's unshot radiosity through its row of F. Here EVERY element
// shoots at once, by rays and with no F: each step shoots the unshot power Phi_i = A_i dB_i
// with R_k rays (solvers/ray_shooting.h: source i with probability P_i / P, uniform point,
// cosine direction), and the element j hit receives
//     dB_j' += rho_j (P / R_k) (Phi_i / P_i) / A_j      an unbiased estimate of rho_j sum_i F_ji dB_i
//     B_j   += the same,       then every dB_i that was shot is 0.
// In expectation one step is one Jacobi step on the unshot radiosity, so after k steps
// E[B] = sum_{m <= k} (rho F)^m E: the Jacobi iterate, reached with about sum_k R_k rays.
//
// Rays per step follow the unshot power (Bekaert's rule, which minimises the variance for a
// budget of rays, since step k's variance goes like dP_k^2 / R_k): R_k = rays * dP_k / P_E,
// at least min(rays, 1000); the first step shoots `rays`.
//
// Residual: the relative unshot power sum_i A_i sum_c dB_ic / sum A E (the driver stops when it
// falls below the tolerance): in expectation the residual of the shot solution, as Southwell's.
// Standard error: the per-ray variance of every step's received dB (Q - S^2 / R, ray_shooting.h),
// summed over the steps, square-rooted. It leaves out the covariance that a step's noise
// passes on through the later steps' sources (spread over the many elements those rays reach;
// tests/test_stochastic.cpp checks the estimate against the spread over seeds).
// Parameters: rays, tolerance, max_iterations (one iteration = one step of rays), seed.
#include <algorithm>
#include <cmath>

#include "solvers/ray_shooting.h"
#include "solvers/solver_support.h"

namespace rad {

class StochasticShooting final : public Solver {
public:
    explicit StochasticShooting(const Params& params)
        : rays_(std::uint64_t(params.integer("rays"))), seed_parameter_(params.integer("seed")) {}

    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::None, .shoots = true,
                                          .error_model = ErrorModel::Stochastic};

    void init(RadiositySystem& system, SolverState& state) override {
        shooter_ = std::make_unique<RayShooter>(system.mesh, sharedRays(system, own_scene_));
        seed_ = stochasticSeed(system.run(), seed_parameter_);
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity.push_back(system.emission(i));
        state.unshot = state.radiosity;  // dB = E: nothing is shot yet
        variance_.assign(system.size(), Rgb(0.0));
        emitted_ = power(system, state.unshot);
        step_ = 0;
        measure(system, state);
    }

    void step(RadiositySystem& system, SolverState& state) override {
        const std::size_t n = system.size();
        std::vector<Rgb> phi(n);
        for (std::size_t i = 0; i < n; ++i) phi[i] = state.unshot[i] * system.area(i);  // Phi_i = A_i dB_i
        const double unshot = power(system, state.unshot);
        const double share = emitted_ > 0.0 ? unshot / emitted_ : 1.0;
        const auto rays = std::max<std::uint64_t>(std::min<std::uint64_t>(rays_, 1000),
                                                  std::uint64_t(std::ceil(double(rays_) * share)));  // R_k ~ dP_k
        shooter_->shoot(phi, rays, seed_, stepStream(2, step_++), system.run(), batch_);
        for (std::size_t j = 0; j < n; ++j) {
            state.unshot[j] = batch_.received[j];  // every dB_i was shot; dB_j is what arrived
            state.radiosity[j] += batch_.received[j];  // B_j += rho_j sum_i F_ji dB_i (estimated)
            variance_[j] += batch_.variance(j);
        }
        state.last_element = -1;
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
    double emitted_ = 0.0;
    std::unique_ptr<EmbreeScene> own_scene_;
    std::unique_ptr<RayShooter> shooter_;
    RayBatch batch_;
    std::vector<Rgb> variance_;
};

}  // namespace rad

RAD_REGISTER_SOLVER(rad::StochasticShooting, "stochastic_shooting",
                    "incremental stochastic shooting: every element's unshot power by rays, no F stored",
                    rad::stochasticSolverParams(100000, 1e-4, 100000,
                                                "rays of the first step (later steps: in proportion to the "
                                                "unshot power, at least min(rays, 1000))"))
