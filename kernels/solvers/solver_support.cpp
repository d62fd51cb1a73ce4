#include "solvers/solver_support.h"

#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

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

void ChannelArrays::assign(const std::vector<Rgb>& values) {
    for (int c = 0; c < 3; ++c) {
        channel[c].resize(values.size());
        for (std::size_t i = 0; i < values.size(); ++i) channel[c][i] = values[i][c];
    }
}

Rgb gather(RadiositySystem& system, std::size_t i, const ChannelArrays& radiosity) {
    // A row with rho_i = 0 is never gathered: its product is multiplied by zero.
    if (system.reflectance(i) == Rgb(0.0) && !system.full_computation) return Rgb(0.0);
    const std::span<const double> row = system.form_factors.row(i);
    const double* f = row.data();
    const double *r = radiosity.channel[0].data(), *g = radiosity.channel[1].data(), *b = radiosity.channel[2].data();
    double sum_r = 0.0, sum_g = 0.0, sum_b = 0.0;
    const std::size_t n = row.size();
    if (system.grey) {  // the three channels are equal: compute one, copy it
#pragma omp simd reduction(+ : sum_r)
        for (std::size_t j = 0; j < n; ++j) sum_r += f[j] * r[j];
        return Rgb(sum_r);
    }
#pragma omp simd reduction(+ : sum_r, sum_g, sum_b)
    for (std::size_t j = 0; j < n; ++j) {  // sum_j F_ij B_j, per channel
        sum_r += f[j] * r[j];
        sum_g += f[j] * g[j];
        sum_b += f[j] * b[j];
    }
    return {sum_r, sum_g, sum_b};
}

void startFromEmission(RadiositySystem& system, SolverState& state) {
    state.radiosity.clear();
    for (std::size_t i = 0; i < system.size(); ++i) state.radiosity.push_back(system.emission(i));  // B = E
    computeResidual(system, state);
    state.residual_norm = relativeNorm(system, state.residual);
}

void computeResidual(RadiositySystem& system, SolverState& state) {
    const std::size_t n = system.size();
    state.residual.resize(n);
    ChannelArrays radiosity;
    radiosity.assign(state.radiosity);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 16), [&](const auto& rows) {
        for (std::size_t i = rows.begin(); i != rows.end(); ++i) {
            const Rgb gathered = gather(system, i, radiosity);
            state.residual[i] = system.emission(i) + system.reflectance(i) * gathered - state.radiosity[i];  // r = E + rho F B - B
        }
    });
}

void updateResidual(RadiositySystem& system, SolverState& state, std::size_t i, const Rgb& delta) {
    const std::size_t n = system.size();
    for (std::size_t k = 0; k < n; ++k) {
        if (system.reflectance(k) == Rgb(0.0) && !system.full_computation) continue;  // rho_k F_ki = 0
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
