// none: one element per input polygon, in input order. No parameters.
// The coarsest mesh: the lecture's "constant radiosity over each element" at its crudest.
#include "meshers/mesh_builder.h"

namespace rad {

class NoMeshing final : public Mesher {
public:
    explicit NoMeshing(const Params&) {}
    Mesh build(const Scene& scene, const RunContext&) override {
        MeshBuilder builder(scene);
        for (std::size_t p = 0; p < scene.polygons.size(); ++p) {
            std::vector<int> ids;
            for (const Vec3& v : scene.polygons[p].vertices) ids.push_back(builder.point(int(p), v));
            builder.element(ids, int(p));
        }
        return builder.finish();
    }
    double predictElements(const Scene& scene) const override { return double(scene.polygons.size()); }
};

}  // namespace rad

RAD_REGISTER_MESHER(rad::NoMeshing, "none", "one element per input polygon",
                    std::vector<rad::ParamSpec>{})
