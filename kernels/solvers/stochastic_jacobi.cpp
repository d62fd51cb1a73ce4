// stochastic_jacobi: stochastic Jacobi iteration, incremental then regular, with the regular
// iterates averaged (P. Bekaert, Hierarchical and Stochastic Algorithms for Radiosity, PhD
// thesis, KU Leuven 1999, ch. 5; Dutre, Bekaert, Bala, Advanced Global Illumination, 2nd ed.
// 2006, sect. 6.3; L. Neumann et al., "The stochastic ray method for radiosity", EGWR 1995,
// and Neumann's stochastic iteration).
//
// Jacobi's step B' = E + rho F B needs F; here the product rho F B is estimated by rays:
// R rays carry the power Phi_i = A_i B_i (solvers/ray_shooting.h: source i with probability
// P_i / P, a uniform point on it, a cosine direction), and the element j hit gets
//     B'_j = E_j + sum_rays rho_j (P / R) (Phi_i / P_i) / A_j       E[B'] = E + rho F B.
// Started from B = E, E[B^(k)] is the deterministic Jacobi iterate, whose error falls like
// rho^k: the first iterates are biased. Averaging the iterates after a burn-in removes the
// noise (1/sqrt(iterations)) but the burn-in costs full-size steps. So, as Bekaert does, the
// solver first runs the INCREMENTAL variant (stochastic_shooting's step: only the unshot
// power is shot, with rays in proportion to it, so that the bias falls geometrically for a
// geometric series of rays, about rays / (1 - rho) in all), and once the unshot power is
// below `burn_in` of the emitted power it switches to REGULAR iterations of `rays` rays each,
// started from that B, whose results are averaged: B = (1/K) sum_{k <= K} B^(k).
//
// Residual (what the driver stops on): an error estimate in the residual's scale (relative to
// sum A E), bias + noise: the relative unshot power sum A |dB| / sum A E (what is not yet
// propagated; in the regular phase, its value at the hand-over, which the regular iterations
// only reduce) plus the relative standard error sum_i A_i sum_c SE_ic / sum A E. The noise
// term is what keeps falling (as 1/sqrt(K)) in the regular phase; the relative change of the
// average falls as 1/K, faster than the error itself, and would stop too early.
// Standard error: per regular iteration the per-ray variance of B' (Q - S^2 / R); the
// average's variance is their sum over K^2 (the noise a step passes on to the next one's
// sources is spread over every element its rays reach and is left out; the spread over seeds
// in tests/test_stochastic.cpp checks the estimate). In the incremental phase, the sum of the
// steps' variances, as stochastic_shooting.
// Parameters: rays (per regular iteration), burn_in, tolerance, max_iterations (one iteration:
// one step of either phase), seed.
#include <algorithm>
#include <cmath>

#include "solvers/ray_shooting.h"
#include "solvers/solver_support.h"

namespace rad {

class StochasticJacobi final : public Solver {
public:
    explicit StochasticJacobi(const Params& params)
        : rays_(std::uint64_t(params.integer("rays"))), burn_in_(params.real("burn_in")),
          seed_parameter_(params.integer("seed")) {}

    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::None,
                                          .error_model = ErrorModel::Stochastic};

    void init(RadiositySystem& system, SolverState& state) override {
        shooter_ = std::make_unique<RayShooter>(system.mesh, sharedRays(system, own_scene_));
        seed_ = stochasticSeed(system.run(), seed_parameter_);
        const std::size_t n = system.size();
        for (std::size_t i = 0; i < n; ++i) state.radiosity.push_back(system.emission(i));
        unshot_ = state.radiosity;  // dB = E
        variance_.assign(n, Rgb(0.0));
        emitted_ = power(system, unshot_);
        regular_ = false;
        averaged_ = 0;
        step_ = 0;
        state.residual_norm = relativeNorm(system, unshot_);  // nothing shot, no noise yet
        state.standard_error = standardErrors(variance_);
    }

    void step(RadiositySystem& system, SolverState& state) override {
        if (regular_) regularStep(system, state);
        else incrementalStep(system, state);
    }

    nlohmann::json statistics() const override { return rayStatistics(shooter_.get()); }

private:
    // Incremental: shoot the unshot power Phi_i = A_i dB_i with rays ~ dP (stochastic_shooting).
    void incrementalStep(RadiositySystem& system, SolverState& state) {
        const std::size_t n = system.size();
        std::vector<Rgb> phi(n);
        for (std::size_t i = 0; i < n; ++i) phi[i] = unshot_[i] * system.area(i);
        const double share = emitted_ > 0.0 ? power(system, unshot_) / emitted_ : 1.0;
        const auto rays = std::max<std::uint64_t>(std::min<std::uint64_t>(rays_, 1000),
                                                  std::uint64_t(std::ceil(double(rays_) * share)));
        shooter_->shoot(phi, rays, seed_, stepStream(1, step_++), system.run(), batch_);
        for (std::size_t j = 0; j < n; ++j) {
            unshot_[j] = batch_.received[j];
            state.radiosity[j] += batch_.received[j];  // B_j += rho_j sum_i F_ji dB_i (estimated)
            variance_[j] += batch_.variance(j);
        }
        state.standard_error = standardErrors(variance_);
        const double unshot = relativeNorm(system, unshot_);
        state.residual_norm = unshot + relativeNorm(system, state.standard_error);  // bias + noise
        if (unshot < burn_in_) {
            // Hand over: the regular iterations start from this B, their average replaces it.
            regular_ = true;
            iterate_ = state.radiosity;
            handed_over_at_ = unshot;
            sum_.assign(n, Rgb(0.0));
            variance_.assign(n, Rgb(0.0));
        }
    }

    // Regular: B' = E + rho F B by rays carrying Phi_i = A_i B_i; B = the average of the B'.
    void regularStep(RadiositySystem& system, SolverState& state) {
        const std::size_t n = system.size();
        std::vector<Rgb> phi(n);
        for (std::size_t i = 0; i < n; ++i) phi[i] = iterate_[i] * system.area(i);
        shooter_->shoot(phi, rays_, seed_, stepStream(3, step_++), system.run(), batch_);
        ++averaged_;
        const double k = double(averaged_);
        for (std::size_t j = 0; j < n; ++j) {
            iterate_[j] = system.emission(j) + batch_.received[j];  // B'_j = E_j + rho_j (F B)_j (estimated)
            sum_[j] += iterate_[j];
            state.radiosity[j] = sum_[j] / k;  // the average of the regular iterates
            variance_[j] += batch_.variance(j);
        }
        state.standard_error = standardErrors(variance_, 1.0 / k);  // sqrt(sum_k Var_k) / K
        state.residual_norm = handed_over_at_ + relativeNorm(system, state.standard_error);  // bias + noise
    }

    std::uint64_t rays_;
    double burn_in_;
    std::int64_t seed_parameter_;
    std::uint64_t seed_ = 1, step_ = 0;
    double emitted_ = 0.0, handed_over_at_ = 0.0;
    bool regular_ = false;
    long averaged_ = 0;
    std::unique_ptr<EmbreeScene> own_scene_;
    std::unique_ptr<RayShooter> shooter_;
    RayBatch batch_;
    std::vector<Rgb> unshot_, iterate_, sum_, variance_;
};

std::vector<ParamSpec> stochasticJacobiParams() {
    // Defaults: on the Cornell box at max_edge 0.05 (1,287 elements) the relative standard error
    // reaches 0.03 after about 17 regular iterations, 1.2 million rays in all.
    auto specs = stochasticSolverParams(50000, 0.03, 1000, "rays per regular iteration (the incremental start: "
                                                           "in proportion to the unshot power)");
    specs.push_back(ParamSpec::real("burn_in", 1e-3, 1e-12, 1.0,
                                    "relative unshot power at which the incremental start hands over to the "
                                    "averaged regular iterations"));
    return specs;
}

}  // namespace rad

RAD_REGISTER_SOLVER(rad::StochasticJacobi, "stochastic_jacobi",
                    "stochastic Jacobi by rays (incremental start, then averaged regular iterations), no F stored",
                    rad::stochasticJacobiParams())
