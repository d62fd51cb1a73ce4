// Shared pieces of the solver kernels, so that each solver stays a page long: the
// parameters every iterative solver has, the residual and its norm.
#pragma once

#include <algorithm>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/stages.h"

namespace rad {

// tolerance and max_iterations (read by the driver, which owns the loop).
std::vector<ParamSpec> iterativeSolverParams();
// The above plus `step` = sweep | row, for gathering solvers.
std::vector<ParamSpec> gatheringSolverParams();

// B as three arrays, one per channel, 64-byte aligned and padded with zeros like the rows
// of F (core/aligned.h), so that gathering streams F once with SIMD and no scalar tail.
struct ChannelArrays {
    AlignedVector<double> channel[3];
    void assign(const std::vector<Rgb>& values);
    void set(std::size_t i, const Rgb& value) {
        for (int c = 0; c < 3; ++c) channel[c][i] = value[c];
    }
};

// Does row i take part in gathering? Not when rho_i = 0: its product is multiplied by zero
// (unless --effects all asked for every computation).
inline bool gathers(const RadiositySystem& system, std::size_t i) {
    return system.full_computation || system.reflectance(i) != Rgb(0.0);
}

// Rows gathered together: each load of B then serves this many rows of F, which keeps the
// loop at the speed of memory (bench/bench_sweep.cpp measures it).
inline constexpr std::size_t kGatherRows = 4;

// Gathered radiosity of rows first .. first + count - 1 (count <= kGatherRows):
// gathered[k] = sum_j F_ij B_j with i = first + k (the product F B, a few rows of it).
// A row that does not gather() gives 0 and its F row is never read (nor computed).
void gatherRows(RadiositySystem& system, std::size_t first, std::size_t count, const ChannelArrays& radiosity,
                Rgb* gathered);
// The same for one row: sum_j F_ij B_j.
inline Rgb gather(RadiositySystem& system, std::size_t i, const ChannelArrays& radiosity) {
    Rgb gathered;
    gatherRows(system, i, 1, radiosity, &gathered);
    return gathered;
}

// The whole product F B, rows in parallel in blocks of kGatherRows: visit(i, sum_j F_ij B_j)
// for every element i (each i once, from some thread).
template <class Visit>
void gatherEveryRow(RadiositySystem& system, const ChannelArrays& radiosity, Visit visit) {
    const std::size_t n = system.size(), blocks = (n + kGatherRows - 1) / kGatherRows;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 4), [&](const auto& range) {
        for (std::size_t block = range.begin(); block != range.end(); ++block) {
            const std::size_t first = block * kGatherRows, count = std::min(kGatherRows, n - first);
            Rgb gathered[kGatherRows];
            gatherRows(system, first, count, radiosity, gathered);
            for (std::size_t k = 0; k < count; ++k) visit(first + k, gathered[k]);
        }
    });
}

// Iteration 0 of a gathering or direct solver: B = E, with its exact residual; or, when the
// driver put a starting guess in state.radiosity (a warm start after the mesh was refined),
// that guess with its residual.
void startIteration(RadiositySystem& system, SolverState& state);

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
