// Shared services over one mesh, built on first use and kept with it: any stage that needs
// rays or the occlusion analysis asks here instead of building its own, so a run builds the
// Embree scene once whether the Monte Carlo form factors, a stochastic solver or final
// gathering use it.
//
//   rays():      one Embree scene of the mesh's elements (formfactors/embree_scene.h)
//   occlusion(): the conservative occlusion analysis (core/occlusion.h), set up once; its
//                rows of the pair table are made as kernels read them
//   sceneOcclusion(): its scene-level answer (is any pair possibly blocked?), once
//
// Both are thread-safe: the first caller builds, the others wait and share. The mesh must
// outlive the services (the driver keeps them together).
#pragma once

#include <memory>
#include <mutex>

#include "core/context.h"
#include "core/occlusion.h"
#include "core/types.h"

namespace rad {

class EmbreeScene;

class SceneServices {
public:
    explicit SceneServices(const Mesh& mesh);
    ~SceneServices();
    SceneServices(const SceneServices&) = delete;
    SceneServices& operator=(const SceneServices&) = delete;

    const Mesh& mesh() const { return mesh_; }
    const EmbreeScene& rays();
    const OcclusionAnalysis& occlusion();
    // `context` (optional): progress ("occlusion") and cancellation for the first caller, who
    // computes it. On meshes of kRaysFrom elements or more it tries rays first (the shared
    // Embree scene, which the ray-based kernels use too).
    const SceneOcclusion& sceneOcclusion(const RunContext* context = nullptr);
    bool hasOcclusion() const { return occlusion_ != nullptr; }  // set up already (statistics, tests)
    static constexpr std::size_t kRaysFrom = 2000;
    bool hasRays() const { return rays_ != nullptr; }  // built already (statistics, tests)

private:
    const Mesh& mesh_;
    std::once_flag rays_once_, occlusion_once_;
    std::unique_ptr<EmbreeScene> rays_;
    std::unique_ptr<OcclusionAnalysis> occlusion_;
};

}  // namespace rad
