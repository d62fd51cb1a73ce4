// gouraud: the element values averaged at the mesh vertices and interpolated inside each
// element (Gouraud display, lecture section 7):
//     B_v = sum_{i at v} A_i B_i / sum_{i at v} A_i      (area-weighted, within a surface:
//                                                          the mesh shares points only there)
//     B(x) = sum_k w_k(x) B_vk                            (mean value coordinates of x in the
//                                                          element, Floater 2003; bilinear-like
//                                                          on quads, linear on triangles)
// Continuous across the elements of a surface, so the mesh no longer shows; but it is only as
// good as the solution is fine: a shadow edge that crosses an element is smeared over it, and
// the vertex average flattens the peaks. This is what the error measure's "smooth" probe
// error and the sandbox's scene view show. No parameters.
#include "accuracy/error_measure.h"
#include "core/display.h"
#include "io/output.h"

namespace rad {

class GouraudDisplay final : public Display {
public:
    explicit GouraudDisplay(const Params&) {}

    void prepare(const Mesh& mesh, const std::vector<Rgb>& radiosity, const RunContext&) override {
        mesh_ = &mesh;
        at_vertices_ = vertexAveraged(mesh, radiosity);  // B_v
    }

    Rgb radiosityAt(long element, const Vec3& point, std::uint64_t) const override {
        return interpolateInElement(*mesh_, element, at_vertices_, point);  // sum_k w_k(x) B_vk
    }

private:
    const Mesh* mesh_ = nullptr;
    std::vector<Rgb> at_vertices_;
};

}  // namespace rad

RAD_REGISTER_DISPLAY(rad::GouraudDisplay, "gouraud",
                     "vertex values (area-weighted averages) interpolated inside the element", {})
