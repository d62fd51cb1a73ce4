// One element per polygon, but the loop stops one polygon early (p + 1 < size): the last
// polygon of every scene has no elements, and its area is lost.
#include <vector>

#include "core/plugin.h"
#include "meshers/mesh_builder.h"

RAD_PLUGIN()

namespace {

using namespace rad;

class DropsPolygon final : public Mesher {
public:
    explicit DropsPolygon(const Params&) {}
    Mesh build(const Scene& scene, const RunContext&) override {
        MeshBuilder builder(scene);
        for (std::size_t p = 0; p + 1 < scene.polygons.size(); ++p) {  // the last one left out: wrong
            std::vector<int> ids;
            for (const Vec3& v : scene.polygons[p].vertices) ids.push_back(builder.point(int(p), v));
            builder.element(ids, int(p));
        }
        return builder.finish();
    }
};

}  // namespace

RAD_REGISTER_MESHER(DropsPolygon, "drops_polygon", "wrong: the last polygon dropped", std::vector<rad::ParamSpec>{})
