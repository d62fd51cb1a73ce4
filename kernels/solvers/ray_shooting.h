// Support for the stochastic solvers (stochastic_jacobi, stochastic_shooting,
// stochastic_southwell): one batch of power-carrying rays, the machinery they share, so that
// each solver file keeps only its iteration.
//
// A batch shoots R rays. Ray k picks its source i with probability p_i = P_i / P, where
// P_i = sum_c Phi_ic is the scalar power the caller gives element i and P = sum_i P_i, starts
// at a uniform point of A_i and leaves in a cosine-weighted direction (pdf cos / pi), so that
// it lands on element j with probability p_i F_ij (Bekaert 1999, ch. 5; Dutre, Bekaert, Bala,
// Advanced Global Illumination, sect. 6.3). The element hit, front side only, receives
//
//     X_kjc = rho_jc (P / R) (Phi_ic / P_i) / A_j                    (radiosity, W/m^2)
//
// whose sum over the R rays has the mean R sum_i p_i F_ij X = rho_jc sum_i F_ij Phi_ic / A_j
// = rho_jc sum_i F_ji (Phi_ic / A_i) (reciprocity A_i F_ij = A_j F_ji): exactly what shooting
// the radiosity Phi_i / A_i brings to j, without bias and without any F stored. A ray that
// escapes or hits a back side carries its power away (absorbed there).
//
// Per element the batch returns the sum S_j = sum_k X_kj and the sum of squares Q_j, so that
// the variance of S_j is estimated from the per-ray contributions as
//     Var(S_jc) ~ Q_jc - S_jc^2 / R                                   (R i.i.d. rays).
// Its limit: an element that no ray of the batch hits (expected hits R p_j F well below 1, e.g.
// a 1e-4-wide square seen from 1 m, scenes/hard/tiny_far) gets S = Q = 0, an estimate of 0 and a
// standard error of 0. Rays cannot resolve what receives less than about one ray per batch.
//
// Determinism: rays go in blocks of kBlockRays; block b draws from its own generator keyed by
// (seed, stream, b), writes only its own slots of a per-ray table, and the table is summed in
// ray order, so the same seed gives the same bits on any thread count. Blocks run in
// parallel (TBB), rays in Embree packets of 16 (rtcIntersect16); cancellation is checked per
// block.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/context.h"
#include "core/stages.h"
#include "core/types.h"
#include "formfactors/embree_scene.h"

namespace rad {

struct RayBatch {
    std::vector<Rgb> received;  // S_j
    std::vector<Rgb> squares;   // Q_j
    std::uint64_t rays = 0;
    std::uint64_t hits = 0;     // front-side hits (the rest escaped or hit a back side)
    // Estimated variance of received[j], per channel: Q - S^2 / R.
    Rgb variance(std::size_t j) const;
};

class RayShooter {
public:
    static constexpr std::size_t kBlockRays = 256;
    static constexpr std::uint64_t kChunkRays = std::uint64_t(1) << 20;  // a multiple of kBlockRays

    RayShooter(const Mesh& mesh, const EmbreeScene& scene);

    // Shoots `rays` rays carrying the power `power` (W per channel, Phi_i = A_i B_i for a
    // radiosity B; non-negative) into `out` (resized and zeroed). Nothing is shot when the
    // power is zero.
    void shoot(const std::vector<Rgb>& power, std::uint64_t rays, std::uint64_t seed, std::uint64_t stream,
               const RunContext& context, RayBatch& out) const;
    // The same from one source element only (stochastic Southwell): no source sampling.
    void shootFrom(std::size_t source, const Rgb& power, std::uint64_t rays, std::uint64_t seed,
                   std::uint64_t stream, const RunContext& context, RayBatch& out) const;

    std::uint64_t raysTraced() const { return traced_; }

private:
    // Traces rays [0, rays) with sources picked by `pick(u)` (u uniform in [0, 1)), writing
    // the source and the element hit (-1: none) of ray k to sources[k], targets[k].
    template <class Pick>
    void trace(std::uint64_t first_ray, std::uint64_t rays, std::uint64_t seed, std::uint64_t stream,
               const RunContext& context, Pick pick, std::vector<std::int32_t>& sources,
               std::vector<std::int32_t>& targets) const;
    // The whole batch: chunks traced, then summed in ray order into out.
    template <class Pick>
    void run(std::uint64_t rays, std::uint64_t seed, std::uint64_t stream, const RunContext& context, Pick pick,
             const std::vector<Rgb>& power, double total, RayBatch& out) const;
    void accumulate(const std::vector<Rgb>& power, double total, std::uint64_t rays,
                    const std::vector<std::int32_t>& sources, const std::vector<std::int32_t>& targets,
                    RayBatch& out) const;

    void buildAliasTable(const std::vector<Rgb>& power, double total) const;

    const Mesh& mesh_;
    const EmbreeScene& scene_;
    std::vector<ElementSampler> samplers_;
    std::vector<Frame> frames_;
    std::vector<Rgb> receives_;  // rho_j / A_j
    mutable std::vector<Rgb> carried_;  // per source: (P / R) Phi_i / P_i
    mutable std::vector<std::int32_t> sources_, targets_;  // per-ray table, reused
    mutable std::vector<double> alias_probability_;       // the sources' alias table
    mutable std::vector<std::int32_t> alias_;
    mutable std::uint64_t traced_ = 0;
};

// The stochastic solvers' parameters: tolerance and max_iterations (iterativeSolverParams,
// with these defaults), `rays` per iteration and `seed` (0: the run's seed).
std::vector<ParamSpec> stochasticSolverParams(std::int64_t rays, double tolerance, std::int64_t max_iterations,
                                              const std::string& rays_doc);
// The seed a stochastic solver draws from: its `seed` parameter, or the run's when that is 0.
std::uint64_t stochasticSeed(const RunContext& context, std::int64_t seed_parameter);
// The run's shared Embree scene (core/services.h), or one of the solver's own (kept in `own`)
// when the system has no services (a solver driven by hand).
const EmbreeScene& sharedRays(const RadiositySystem& system, std::unique_ptr<EmbreeScene>& own);
// What the stochastic solvers report in run.json (Solver::statistics): the rays they traced.
inline nlohmann::json rayStatistics(const RayShooter* shooter) {
    return {{"rays_traced", shooter ? shooter->raysTraced() : 0}};
}
// The per-element standard error sqrt(variance), per channel.
std::vector<Rgb> standardErrors(const std::vector<Rgb>& variance, double scale = 1.0);
// One random-number stream per solver and step: (salt << 48) | step.
inline std::uint64_t stepStream(std::uint64_t salt, std::uint64_t step) { return (salt << 48) | step; }

}  // namespace rad
