#include "solvers/solver_support.h"

#include <algorithm>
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

SolverLimits solverLimits(const KernelEntry<Solver>& entry, const Params& params) {
    SolverLimits limits;
    const auto& values = params.values();
    if (values.count("tolerance")) limits.tolerance = params.real("tolerance");
    if (values.count("max_iterations")) limits.max_iterations = params.integer("max_iterations");
    if (entry.traits.direct) limits.max_iterations = 1;
    return limits;
}

std::vector<ParamSpec> gatheringSolverParams() {
    auto specs = iterativeSolverParams();
    specs.push_back(ParamSpec::word("step", "sweep", {"sweep", "row"},
                                    "one iteration updates every element (sweep) or one element (row)"));
    return specs;
}

void ChannelArrays::assign(const std::vector<Rgb>& values) {
    for (int c = 0; c < 3; ++c) {
        channel[c].assign(paddedLength(values.size()), 0.0);  // the padding stays zero
        for (std::size_t i = 0; i < values.size(); ++i) channel[c][i] = values[i][c];
    }
}

namespace {

// kSimdDoubles doubles in one register (GCC/Clang vector extension: AVX-512 here, split
// into narrower registers by the compiler on machines without it).
typedef double Lanes __attribute__((vector_size(kSimdBytes), aligned(kSimdBytes)));

// sums[r][c] = sum_j rows[r][j] * channel c of B[j], for Rows rows and Channels channels
// (1 for grey scenes, 3 for colour), every B load shared by the rows.
template <std::size_t Rows, std::size_t Channels>
void gatherLanes(const double* const* rows, const ChannelArrays& radiosity, std::size_t length, Rgb* sums) {
    const Lanes* f[Rows];
    for (std::size_t r = 0; r < Rows; ++r) f[r] = reinterpret_cast<const Lanes*>(rows[r]);
    const Lanes* b[Channels];
    for (std::size_t c = 0; c < Channels; ++c) b[c] = reinterpret_cast<const Lanes*>(radiosity.channel[c].data());
    Lanes accumulated[Rows][Channels] = {};
    for (std::size_t v = 0; v < length / kSimdDoubles; ++v) {
        Lanes b_v[Channels];
        for (std::size_t c = 0; c < Channels; ++c) b_v[c] = b[c][v];
        for (std::size_t r = 0; r < Rows; ++r) {
            const Lanes f_v = f[r][v];
            for (std::size_t c = 0; c < Channels; ++c) accumulated[r][c] += f_v * b_v[c];  // F_ij B_j, 8 j at once
        }
    }
    for (std::size_t r = 0; r < Rows; ++r) {
        for (std::size_t c = 0; c < Channels; ++c) {
            double sum = 0.0;
            for (std::size_t lane = 0; lane < kSimdDoubles; ++lane) sum += accumulated[r][c][lane];
            sums[r][c] = sum;
        }
        if (Channels == 1) sums[r] = Rgb(sums[r][0]);  // grey: the three channels are equal
    }
}

template <std::size_t Channels>
void gatherLanes(std::size_t rows_count, const double* const* rows, const ChannelArrays& radiosity,
                 std::size_t length, Rgb* sums) {
    switch (rows_count) {
        case 1: return gatherLanes<1, Channels>(rows, radiosity, length, sums);
        case 2: return gatherLanes<2, Channels>(rows, radiosity, length, sums);
        case 3: return gatherLanes<3, Channels>(rows, radiosity, length, sums);
        default: return gatherLanes<4, Channels>(rows, radiosity, length, sums);
    }
}
static_assert(kGatherRows == 4, "gatherLanes dispatches on up to 4 rows");

}  // namespace

void gatherRows(RadiositySystem& system, std::size_t first, std::size_t count, const ChannelArrays& radiosity,
                Rgb* gathered) {
    const double* rows[kGatherRows];
    std::size_t which[kGatherRows];  // gathered[which[r]] comes from rows[r]
    std::size_t wanted = 0;
    for (std::size_t k = 0; k < count; ++k) {
        gathered[k] = Rgb(0.0);
        if (!gathers(system, first + k)) continue;
        rows[wanted] = system.formFactors().row(first + k).data();
        which[wanted++] = k;
    }
    if (wanted == 0) return;
    Rgb sums[kGatherRows];
    const std::size_t length = paddedLength(system.size());
    if (system.grey) gatherLanes<1>(wanted, rows, radiosity, length, sums);
    else gatherLanes<3>(wanted, rows, radiosity, length, sums);
    for (std::size_t r = 0; r < wanted; ++r) gathered[which[r]] = sums[r];
}

void startIteration(RadiositySystem& system, SolverState& state) {
    if (state.radiosity.size() != system.size()) {  // no warm start given: B = E
        state.radiosity.clear();
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity.push_back(system.emission(i));
    }
    computeResidual(system, state);
    state.residual_norm = relativeNorm(system, state.residual);
}

void computeResidual(RadiositySystem& system, SolverState& state) {
    const std::size_t n = system.size();
    state.residual.resize(n);
    ChannelArrays radiosity;
    radiosity.assign(state.radiosity);
    gatherEveryRow(system, radiosity, [&](std::size_t i, const Rgb& gathered) {
        state.residual[i] = system.emission(i) + system.reflectance(i) * gathered - state.radiosity[i];  // r = E + rho F B - B
    });
}

void updateResidual(RadiositySystem& system, SolverState& state, std::size_t i, const Rgb& delta) {
    const std::size_t n = system.size();
    for (std::size_t k = 0; k < n; ++k) {
        if (!gathers(system, k)) continue;  // rho_k F_ki = 0
        const double f_ki = system.formFactors().row(k)[i];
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
