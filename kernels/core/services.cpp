#include "core/services.h"

#include "formfactors/embree_scene.h"

namespace rad {

SceneServices::SceneServices(const Mesh& mesh) : mesh_(mesh) {}
SceneServices::~SceneServices() = default;

const EmbreeScene& SceneServices::rays() {
    std::call_once(rays_once_, [&] { rays_ = std::make_unique<EmbreeScene>(mesh_); });
    return *rays_;
}

const OcclusionAnalysis& SceneServices::occlusion() {
    std::call_once(occlusion_once_, [&] { occlusion_ = std::make_unique<OcclusionAnalysis>(mesh_); });
    return *occlusion_;
}

const SceneOcclusion& SceneServices::sceneOcclusion(const RunContext* context) {
    return occlusion().sceneLevel(context, mesh_.size() >= kRaysFrom ? &rays() : nullptr);  // kept by the analysis
}

}  // namespace rad
