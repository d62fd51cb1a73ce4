// The reference path tracer: the radiosity of the continuous scene at points, by diffuse
// path tracing on Embree, sharing nothing with the radiosity pipeline (no mesh, no form
// factors, no linear system). It is what `radiosity reference` runs.
//
// Estimator, for a point x with reflectance rho(x) and emission E(x):
//   B(x) = E(x) + rho(x) G(x),  G(x) = integral over the scene of B(y) cos_x cos_y / (pi r^2) V dA_y
// G = G_E + G_R: G_E (light arriving straight from the emitters) by next-event estimation,
// a point sampled on an emitter by power, combined by the balance heuristic with the cosine
// ray's hits on emitters (which keeps its variance finite near an emitter's edges); G_R
// (light reflected by the scene) by one cosine-weighted ray to the first surface y, whose
// reflected part rho(y) G(y) is estimated the same way, recursively, with Russian roulette
// after the first bounces.
#pragma once

#include <cstdint>

#include "accuracy/reference.h"
#include "core/context.h"
#include "core/types.h"

namespace rad {

struct PathTracerOptions {
    std::uint64_t seed = 1;
    int threads = 0;                       // 0: every core; the result does not depend on it
    int probes_per_surface = 64;           // stratified over each surface's area, from the seed
    std::uint64_t probe_seed = 0;          // where the probes lie: from this seed (0: from `seed`), so that
                                           // independent estimates can be made at another run's probes
    long paths_per_probe = 4096;           // radiosity estimates at each probe
    long min_paths_per_surface = 1 << 16;  // area-mean estimates, at least
    long max_paths_per_surface = 1 << 24;  // and at most
    double target_relative_error = 0.003;  // per surface, every channel: stop adding paths there
};

// Computes a scene's reference. Reports progress as "reference"; cancellable.
Reference computeReference(const Scene& scene, const PathTracerOptions& options, const RunContext& context);

}  // namespace rad
