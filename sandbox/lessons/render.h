// Scene images for the lessons' headless figures, rendered by rays: one Embree ray per
// sub-pixel from a pinhole camera, the element it hits shaded by the caller (its radiosity,
// flat or Gouraud-interpolated, or a false colour), averaged over a few stratified rays per
// pixel (anti-aliasing). No display, no OpenGL.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>

#include "core/types.h"
#include "figures/canvas.h"
#include "figures/chart.h"

namespace rad {
class EmbreeScene;
}

namespace rad::lessons {

struct RenderSettings {
    int width = 400, height = 400;
    int rays_per_axis = 3;  // rays_per_axis^2 rays per pixel, stratified
    Camera camera;
};

// The display colour (each channel in [0, 1], already tone-mapped) of element `element` seen
// at world point `point`; called from several threads. `sample_key` numbers the sub-pixel
// ray (the same on any thread count), for a random display kernel's numbers.
using Shader = std::function<Rgb(long element, const Vec3& point, std::uint64_t sample_key)>;

class SceneRenderer {
public:
    explicit SceneRenderer(const Mesh& mesh);
    ~SceneRenderer();
    fig::Image render(const RenderSettings& settings, const Shader& shade) const;

private:
    const Mesh& mesh_;
    std::unique_ptr<EmbreeScene> embree_;
};

// Where the world point lands in the image of `settings` (pixel coordinates, y down, as
// fig::Canvas takes them), or nothing when it is behind the camera.
std::optional<fig::Point> projectToImage(const RenderSettings& settings, const Vec3& point);

// A camera that sees the whole mesh from in front of its bounding box (for scenes without one).
Camera defaultCamera(const Mesh& mesh);

// Display encoding of a radiosity (W/m^2): v = exposure B, Reinhard v / (1 + v), then 1/2.2 gamma.
Rgb toneMap(const Rgb& radiosity, double exposure);
// The exposure that shows a closed room's mean radiosity B = P / (A (1 - rho)) as mid-grey.
double automaticExposure(const Mesh& mesh);
// A false-colour ramp for t in [0, 1]: dark blue, blue, cyan, yellow, red.
Rgb falseColour(double t);

}  // namespace rad::lessons
