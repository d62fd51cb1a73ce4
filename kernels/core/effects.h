// Simulate only the effects a scene calls for. Before solving, the analysis decides for
// each effect whether the scene needs it, and says why:
//   visibility       can anything block anything? (a convex room: no shadow rays at all)
//   color            is every reflectance and emission grey? (then one channel is enough)
//   interreflection  is any reflectance above zero? (rho = 0 everywhere: B = E, no F)
//   emitters         does anything emit? (nothing: B = 0 at once)
// The driver and the kernels act on the decisions (see driver.cpp, formfactors/auto.cpp,
// solvers/direct.cpp); `--effects all` (RunContext::full_computation) forces everything.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/occlusion.h"
#include "core/types.h"

namespace rad {

struct EffectDecision {
    bool simulated = true;
    std::string reason;
};

struct Effects {
    EffectDecision visibility, color, interreflection, emitters;
    bool forced = false;  // --effects all
    nlohmann::json toJson() const;
};

// The decisions for a mesh; `occlusion` is its scene-level occlusion answer
// (OcclusionAnalysis::sceneLevel, which stops at the first blocked pair). With force_all every
// effect is simulated (the reasons still say what the analysis found).
Effects analyseEffects(const Mesh& mesh, const SceneOcclusion& occlusion, bool force_all);

}  // namespace rad
