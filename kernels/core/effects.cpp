#include "core/effects.h"

namespace rad {

nlohmann::json Effects::toJson() const {
    nlohmann::json out;
    for (const auto& [key, decision] : {std::pair{"visibility", &visibility}, std::pair{"color", &color},
                                        std::pair{"interreflection", &interreflection},
                                        std::pair{"emitters", &emitters}})
        out[key] = {{"simulated", decision->simulated}, {"reason", decision->reason}};
    out["forced"] = forced;
    return out;
}

Effects analyseEffects(const Mesh& mesh, const SceneOcclusion& occlusion, bool force_all) {
    Effects effects;
    effects.forced = force_all;
    const std::string forced = force_all ? " (simulated anyway: --effects all)" : "";

    // (No pair is named: which blocked pair is found first depends on the threads' timing.)
    if (!occlusion.possibly_blocked) {
        effects.visibility = {force_all, "no surface can come between two others (" +
                                             std::to_string(occlusion.facing_pairs) +
                                             " facing pairs, none possibly blocked): no visibility tests" + forced};
    } else {
        effects.visibility = {true, "a third surface may come between facing elements (the analysis stops at the "
                                    "first such pair)"};
    }

    bool grey = true, reflects = false, emits = false;
    for (const Element& e : mesh.elements) {
        grey &= e.reflectance.r == e.reflectance.g && e.reflectance.g == e.reflectance.b &&
                e.emission.r == e.emission.g && e.emission.g == e.emission.b;
        reflects |= e.reflectance != Rgb(0.0);
        emits |= e.emission != Rgb(0.0);
    }
    effects.color = grey ? EffectDecision{force_all, "every reflectance and emission is grey: one channel is gathered "
                                                     "and copied to the others (direct: one factorisation)" + forced}
                         : EffectDecision{true, "some reflectance or emission is coloured: three channels"};
    effects.interreflection =
        reflects ? EffectDecision{true, "some surface reflects (rho > 0)"}
                 : EffectDecision{force_all, "rho = 0 everywhere: B = E, no form factors needed" + forced};
    effects.emitters = emits ? EffectDecision{true, "the scene emits light"}
                             : EffectDecision{force_all, "nothing emits: the solution is B = 0" + forced};
    return effects;
}

}  // namespace rad
