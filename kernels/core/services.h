// Shared services over one mesh, built on first use and kept with it: any stage that needs
// rays or the occlusion analysis asks here instead of building its own, so a run builds the
// Embree scene once whether the Monte Carlo form factors, a stochastic solver or final
// gathering use it.
//
//   rays():      one Embree scene of the mesh's elements (formfactors/embree_scene.h)
//   occlusion(): the conservative occlusion analysis (core/occlusion.h)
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
    // `context` (optional): progress ("occlusion") and cancellation for the first caller, who builds it.
    const OcclusionSummary& occlusion(const RunContext* context = nullptr);
    bool hasRays() const { return rays_ != nullptr; }  // built already (statistics, tests)

private:
    const Mesh& mesh_;
    std::once_flag rays_once_, occlusion_once_;
    std::unique_ptr<EmbreeScene> rays_;
    std::unique_ptr<OcclusionSummary> occlusion_;
};

}  // namespace rad
