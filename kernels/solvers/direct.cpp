// direct: Gaussian elimination (Eigen's partial-pivoting LU), the reference solver.
//
//   (I - diag(rho_c) F) B_c = E_c      for each colour channel c
//
// O(N^3) time and one dense N x N matrix per channel: the lecture's point that direct
// methods do not scale (section 6). One step solves; the residual is then measured
// exactly. No parameters.
#include <Eigen/Dense>

#include "solvers/solver_support.h"

namespace rad {

class Direct final : public Solver {
public:
    explicit Direct(const Params&) {}

    bool isDirect() const override { return true; }

    void init(RadiositySystem& system, SolverState& state) override {
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity.push_back(system.emission(i));
        computeResidual(system, state);
        state.residual_norm = relativeNorm(system, state.residual);
    }

    void step(RadiositySystem& system, SolverState& state) override {
        const Eigen::Index n = Eigen::Index(system.size());
        Eigen::MatrixXd f(n, n);
        for (Eigen::Index i = 0; i < n; ++i) {
            const std::span<const double> row = system.form_factors.row(std::size_t(i));
            for (Eigen::Index j = 0; j < n; ++j) f(i, j) = row[std::size_t(j)];
        }
        for (int c = 0; c < 3; ++c) {
            Eigen::VectorXd rho(n), emission(n);
            for (Eigen::Index i = 0; i < n; ++i) {
                rho[i] = system.reflectance(std::size_t(i))[c];
                emission[i] = system.emission(std::size_t(i))[c];
            }
            const Eigen::MatrixXd a = Eigen::MatrixXd::Identity(n, n) - rho.asDiagonal() * f;  // I - rho F
            const Eigen::VectorXd b = a.partialPivLu().solve(emission);
            for (Eigen::Index i = 0; i < n; ++i) state.radiosity[std::size_t(i)][c] = b[i];
        }
        computeResidual(system, state);
        state.residual_norm = relativeNorm(system, state.residual);
    }
};

}  // namespace rad

RAD_REGISTER_SOLVER(rad::Direct, "direct", "Gaussian elimination (LU) of (I - rho F) B = E",
                    std::vector<rad::ParamSpec>{})
