// Scenes built in code for tests: boxes at any size, reflectance and emission, so tests
// can check analytic results on scenes that are not in the repository.
#pragma once

#include <cstdio>
#include <memory>
#include <string>

#include "core/driver.h"
#include "core/types.h"

namespace rad::test {

// One face of a box: the quad o, o+u, o+u+v, o+v, facing along u x v.
inline InputPolygon quad(const Vec3& o, const Vec3& u, const Vec3& v, int surface) {
    InputPolygon p;
    p.vertices = {o, o + u, o + u + v, o + v};
    p.surface = surface;
    p.where = {"test", 0};
    return p;
}

// A closed box [0,sx]x[0,sy]x[0,sz], faces facing inward. Surfaces in order: floor (y=0),
// ceiling, wall_x0, wall_x1, wall_z0, wall_z1, all with reflectance rho; the floor emits
// floor_emission, the other faces other_emission.
inline Scene boxRoom(double rho, double floor_emission, double other_emission, Vec3 size = Vec3(1.0)) {
    Scene scene;
    scene.name = "box";
    scene.path = "box.json";
    const char* names[] = {"floor", "ceiling", "wall_x0", "wall_x1", "wall_z0", "wall_z1"};
    for (int s = 0; s < 6; ++s)
        scene.surfaces.push_back({names[s], Rgb(rho), Rgb(s == 0 ? floor_emission : other_emission)});
    const double X = size.x, Y = size.y, Z = size.z;
    scene.polygons.push_back(quad({0, 0, 0}, {0, 0, Z}, {X, 0, 0}, 0));
    scene.polygons.push_back(quad({0, Y, 0}, {X, 0, 0}, {0, 0, Z}, 1));
    scene.polygons.push_back(quad({0, 0, 0}, {0, Y, 0}, {0, 0, Z}, 2));
    scene.polygons.push_back(quad({X, 0, 0}, {0, 0, Z}, {0, Y, 0}, 3));
    scene.polygons.push_back(quad({0, 0, 0}, {X, 0, 0}, {0, Y, 0}, 4));
    scene.polygons.push_back(quad({0, 0, Z}, {0, Y, 0}, {X, 0, 0}, 5));
    return scene;
}

// A driver over a scene with the given kernels, quiet.
inline std::unique_ptr<Driver> makeDriver(const Scene& scene, const std::string& mesher, const std::string& form_factors,
                                          const std::string& solver, DriverOptions options = {}) {
    auto driver = std::make_unique<Driver>(std::make_shared<Scene>(scene), options, RunContext{});
    driver->setMesher(chooseKernel<Mesher>(mesher, "test"));
    driver->setFormFactors(chooseKernel<FormFactorKernel>(form_factors, "test"));
    driver->setSolver(chooseKernel<Solver>(solver, "test"));
    return driver;
}

// A number as text that reads back the same (std::to_string prints 1e-8 as 0.000000).
inline std::string num(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.17g", v);
    return buffer;
}

// Every registered solver, as a spec with a tolerance (where it takes one).
inline std::vector<std::string> solverSpecs(double tolerance) {
    std::vector<std::string> specs;
    for (const auto& [name, entry] : registry<Solver>().entries()) {
        bool has_tolerance = false, has_step = false;
        for (const ParamSpec& p : entry.params) {
            has_tolerance |= p.name == "tolerance";
            has_step |= p.name == "step";
        }
        const std::string tol = has_tolerance ? ":tolerance=" + num(tolerance) : "";
        specs.push_back(name + tol);
        if (has_step) specs.push_back(name + tol + ",step=row");
    }
    return specs;
}

}  // namespace rad::test
