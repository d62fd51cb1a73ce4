// Shared pieces of the solver kernels, so that each solver stays a page long: the
// parameters every iterative solver has, the residual and its norm.
#pragma once

#include <vector>

#include "core/stages.h"

namespace rad {

// tolerance and max_iterations (read by the driver, which owns the loop).
std::vector<ParamSpec> iterativeSolverParams();
// The above plus `step` = sweep | row, for gathering solvers.
std::vector<ParamSpec> gatheringSolverParams();

// B as three arrays, one per channel, so that a gathering row streams F once, with SIMD.
struct ChannelArrays {
    std::vector<double> channel[3];
    void assign(const std::vector<Rgb>& values);
    void set(std::size_t i, const Rgb& value) {
        for (int c = 0; c < 3; ++c) channel[c][i] = value[c];
    }
};

// Gathered radiosity of element i: sum_j F_ij B_j (the product F B, one row).
Rgb gather(RadiositySystem& system, std::size_t i, const ChannelArrays& radiosity);

// Iteration 0 of a gathering or direct solver: B = E, with its exact residual.
void startFromEmission(RadiositySystem& system, SolverState& state);

// r = E + rho F B - B for every element (one product F B, rows in parallel).
void computeResidual(RadiositySystem& system, SolverState& state);
// After B_i changed by delta: r_k += rho_k F_ki delta for every k, and r_i -= delta.
// O(N), reads column i of F.
void updateResidual(RadiositySystem& system, SolverState& state, std::size_t i, const Rgb& delta);
// sum_i A_i sum_c |v_ic| / sum_i A_i sum_c E_ic (0 when nothing emits).
double relativeNorm(const RadiositySystem& system, const std::vector<Rgb>& values);
// sum_i A_i sum_c v_ic (W, when v is a radiosity).
double power(const RadiositySystem& system, const std::vector<Rgb>& values);

}  // namespace rad
