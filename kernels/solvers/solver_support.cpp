#include "solvers/solver_support.h"

#include <cmath>

namespace rad {

std::vector<ParamSpec> iterativeSolverParams() {
    return {
        ParamSpec::real("tolerance", 1e-6, 0.0, 1.0,
                        "stop when the relative residual sum A|E + rho F B - B| / sum A E falls below this"),
        ParamSpec::integer("max_iterations", 100000, 1, 1000000000,
                           "stop after this many iterations (sweeps, rows or shots) even if not converged"),
    };
}

std::vector<ParamSpec> gatheringSolverParams() {
    auto specs = iterativeSolverParams();
    specs.push_back(ParamSpec::word("step", "sweep", {"sweep", "row"},
                                    "one iteration updates every element (sweep) or one element (row)"));
    return specs;
}

Rgb gather(RadiositySystem& system, std::size_t i, const std::vector<Rgb>& radiosity) {
    const std::span<const double> row = system.form_factors.row(i);
    Rgb sum(0.0);
    for (std::size_t j = 0; j < row.size(); ++j) sum += row[j] * radiosity[j];  // sum_j F_ij B_j
    return sum;
}

void computeResidual(RadiositySystem& system, SolverState& state) {
    const std::size_t n = system.size();
    state.residual.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Rgb gathered = gather(system, i, state.radiosity);
        state.residual[i] = system.emission(i) + system.reflectance(i) * gathered - state.radiosity[i];
    }
}

void updateResidual(RadiositySystem& system, SolverState& state, std::size_t i, const Rgb& delta) {
    const std::size_t n = system.size();
    for (std::size_t k = 0; k < n; ++k) {
        const double f_ki = system.form_factors.row(k)[i];
        if (f_ki != 0.0) state.residual[k] += system.reflectance(k) * f_ki * delta;  // rho_k F_ki dB_i
    }
    state.residual[i] -= delta;
}

double power(const RadiositySystem& system, const std::vector<Rgb>& values) {
    double sum = 0.0;
    for (std::size_t i = 0; i < values.size(); ++i)
        sum += system.area(i) * (values[i].r + values[i].g + values[i].b);
    return sum;
}

double relativeNorm(const RadiositySystem& system, const std::vector<Rgb>& values) {
    double emitted = 0.0, norm = 0.0;
    for (std::size_t i = 0; i < values.size(); ++i) {
        const Rgb& e = system.emission(i);
        emitted += system.area(i) * (std::abs(e.r) + std::abs(e.g) + std::abs(e.b));
        norm += system.area(i) * (std::abs(values[i].r) + std::abs(values[i].g) + std::abs(values[i].b));
    }
    return emitted > 0.0 ? norm / emitted : 0.0;
}

}  // namespace rad
