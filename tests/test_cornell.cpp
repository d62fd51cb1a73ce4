// The Cornell box with both visibility kernels (issue 3, "done when"): the floor in the
// blocks' shadows is darker than the open floor, the sides of the blocks that face the
// coloured walls pick up red and green, and the per-surface mean radiosity of the
// hemicube and Monte Carlo agree within their stated errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace rad {
namespace {

struct Solution {
    std::unique_ptr<Driver> driver;
    std::map<std::string, Rgb> surface_mean;
};

Solution solveCornell(const std::string& form_factors) {
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    Solution out;
    out.driver = test::makeDriver(scene, "uniform:max_edge=0.1", form_factors, "gauss_seidel:tolerance=1e-6");
    out.driver->solve();
    const Mesh& mesh = out.driver->mesh();
    std::map<std::string, double> area;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const std::string& name = mesh.surfaces[std::size_t(mesh.elements[i].surface)].name;
        out.surface_mean[name] += mesh.elements[i].area * out.driver->latest()->radiosity[i];
        area[name] += mesh.elements[i].area;
    }
    for (auto& [name, sum] : out.surface_mean) sum /= area[name];
    return out;
}

// Mean red/green ratio of the block faces whose normal points toward +x (red wall) or -x.
double redOverGreen(const Solution& s, double facing_x) {
    const Mesh& mesh = s.driver->mesh();
    double red = 0, green = 0;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Element& e = mesh.elements[i];
        const std::string& name = mesh.surfaces[std::size_t(e.surface)].name;
        if (name.find("block") == std::string::npos || e.normal.x * facing_x < 0.7) continue;
        red += e.area * s.driver->latest()->radiosity[i].r;
        green += e.area * s.driver->latest()->radiosity[i].g;
    }
    return red / green;
}

// Mean radiosity of floor elements within `radius` of a point (x, z).
double floorNear(const Solution& s, double x, double z, double radius) {
    const Mesh& mesh = s.driver->mesh();
    double sum = 0, area = 0;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Element& e = mesh.elements[i];
        if (mesh.surfaces[std::size_t(e.surface)].name != "floor") continue;
        if (std::hypot(e.centroid.x - x, e.centroid.z - z) > radius) continue;
        const Rgb& b = s.driver->latest()->radiosity[i];
        sum += e.area * (b.r + b.g + b.b);
        area += e.area;
    }
    return sum / area;
}

TEST(CornellBox, ShadowsColourBleedingAndAgreementOfTheVisibilityKernels) {
    const Solution hemicube = solveCornell("hemicube:resolution=256");
    const Solution montecarlo = solveCornell("montecarlo:strategy=hemisphere,samples=4096,seed=7");
    for (const Solution* s : {&hemicube, &montecarlo}) {
        const std::string kernel = s->driver->formFactorKernel().spec();
        // The floor beyond the short block as seen from the light (toward the green wall
        // and the open front, outside the block's footprint) vs open floor by the red wall.
        const double shadow = floorNear(*s, 0.04, 0.06, 0.04), open = floorNear(*s, 0.40, 0.10, 0.06);
        EXPECT_GT(shadow, 0.0) << kernel;
        EXPECT_LT(shadow, 0.8 * open) << kernel << ": shadow " << shadow << " open " << open;
        std::printf("%s: floor in the short block shadow %.3f, open floor %.3f\n", kernel.c_str(), shadow, open);
        // Block faces toward the red wall (+x) are redder than those toward the green wall.
        EXPECT_GT(redOverGreen(*s, +1.0), 1.2 * redOverGreen(*s, -1.0)) << kernel;
    }
    // Per-surface means: the hemicube's stated error on these elements (proximity at the
    // centroid, up to 25% on a pair; far less on averages) and Monte Carlo's 4 standard
    // errors (0.5 / sqrt(4096) per row, relative): within 10% of each other.
    for (const auto& [name, mean] : hemicube.surface_mean) {
        const Rgb& other = montecarlo.surface_mean.at(name);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(mean[c], other[c], 0.10 * std::max(mean[c], other[c])) << name << " channel " << c;
    }
}

}  // namespace
}  // namespace rad
