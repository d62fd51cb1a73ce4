// direct: Gaussian elimination (Eigen's partial-pivoting LU), the reference solver.
//
//   (I - diag(rho_c) F) B_c = E_c      for each colour channel c
//
// O(N^3) time: the lecture's point that direct methods do not scale (section 6). A grey
// scene (the same rho in every channel) needs one factorisation for all three channels;
// rows with rho_i = 0 are identity rows and never read. One step solves; the residual is
// then measured exactly. No parameters.
#include <Eigen/Dense>

#include "solvers/solver_support.h"

namespace rad {

class Direct final : public Solver {
public:
    explicit Direct(const Params&) {}

    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::AllRows, .direct = true};

    void init(RadiositySystem& system, SolverState& state) override {
        startIteration(system, state);
    }

    void step(RadiositySystem& system, SolverState& state) override {
        const Eigen::Index n = Eigen::Index(system.size());
        Eigen::MatrixXd f = Eigen::MatrixXd::Zero(n, n);
        bool grey = true;
        for (Eigen::Index i = 0; i < n; ++i) {
            const Rgb& rho = system.reflectance(std::size_t(i));
            grey &= rho.r == rho.g && rho.g == rho.b;
            if (rho == Rgb(0.0) && !system.full_computation) continue;  // row i of rho F is zero
            const std::span<const double> row = system.formFactors().row(std::size_t(i));
            for (Eigen::Index j = 0; j < n; ++j) f(i, j) = row[std::size_t(j)];
        }
        // One factorisation per distinct matrix: a grey scene has one I - rho F for all
        // three channels (--effects all factors each channel anyway).
        const int factorisations = grey && !system.full_computation ? 1 : 3;
        Eigen::PartialPivLU<Eigen::MatrixXd> lu;
        for (int c = 0; c < 3; ++c) {
            Eigen::VectorXd rho(n), emission(n);
            for (Eigen::Index i = 0; i < n; ++i) {
                rho[i] = system.reflectance(std::size_t(i))[c];
                emission[i] = system.emission(std::size_t(i))[c];
            }
            if (c < factorisations) lu.compute(Eigen::MatrixXd::Identity(n, n) - rho.asDiagonal() * f);  // I - rho F
            const Eigen::VectorXd b = lu.solve(emission);
            for (Eigen::Index i = 0; i < n; ++i) state.radiosity[std::size_t(i)][c] = b[i];
        }
        computeResidual(system, state);
        state.residual_norm = relativeNorm(system, state.residual);
    }
};

}  // namespace rad

RAD_REGISTER_SOLVER(rad::Direct, "direct", "Gaussian elimination (LU) of (I - rho F) B = E",
                    std::vector<rad::ParamSpec>{})
