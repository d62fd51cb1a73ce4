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

// Gathered radiosity of element i: sum_j F_ij B_j (the product F B, one row).
Rgb gather(RadiositySystem& system, std::size_t i, const std::vector<Rgb>& radiosity);

// r = E + rho F B - B for every element (one product F B).
void computeResidual(RadiositySystem& system, SolverState& state);
// After B_i changed by delta: r_k += rho_k F_ki delta for every k, and r_i -= delta.
// O(N), reads column i of F.
void updateResidual(RadiositySystem& system, SolverState& state, std::size_t i, const Rgb& delta);
// sum_i A_i sum_c |v_ic| / sum_i A_i sum_c E_ic (0 when nothing emits).
double relativeNorm(const RadiositySystem& system, const std::vector<Rgb>& values);
// sum_i A_i sum_c v_ic (W, when v is a radiosity).
double power(const RadiositySystem& system, const std::vector<Rgb>& values);

}  // namespace rad
