#include "core/services.h"

#include "formfactors/embree_scene.h"

namespace rad {

SceneServices::SceneServices(const Mesh& mesh) : mesh_(mesh) {}
SceneServices::~SceneServices() = default;

const EmbreeScene& SceneServices::rays() {
    std::call_once(rays_once_, [&] { rays_ = std::make_unique<EmbreeScene>(mesh_); });
    return *rays_;
}

const OcclusionSummary& SceneServices::occlusion(const RunContext* context) {
    std::call_once(occlusion_once_, [&] { occlusion_ = std::make_unique<OcclusionSummary>(analyseOcclusion(mesh_, context)); });
    return *occlusion_;
}

}  // namespace rad
