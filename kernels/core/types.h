// Core data types of the radiosity sandbox: scenes as read from files, meshes of
// elements, and the RGB triples that radiosity is measured in.
//
// Units: positions in scene units (metres for the Cornell box), radiosity and emission
// in W/m^2. Polygons are one-sided and face where their counter-clockwise vertex order
// points (right-hand rule).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace rad {

using Vec3 = glm::dvec3;
using Rgb = glm::dvec3;  // one value per colour channel (r, g, b)

// Where in which file something came from, for error messages: "file:line: what".
struct SourceLocation {
    std::string file;
    int line = 0;  // 0: no line
    std::string str() const {
        return line > 0 ? file + ":" + std::to_string(line) : file;
    }
};

// An image that modulates a surface's reflectance (an MTL map_Kd): linear RGB texels in
// [0, 1], row 0 at the top (texture coordinate v = 1). See scene/texture.h.
struct Texture {
    std::string file;
    int width = 0, height = 0;
    std::vector<Rgb> texels;  // width * height, row by row
};

// A named surface with its diffuse material. Every face of a scene belongs to one.
struct Surface {
    std::string name;
    Rgb reflectance{0.0};         // rho, each channel in [0, 1]
    Rgb emitted_radiosity{0.0};   // B_e = pi * L_e, W/m^2
    // With a texture, an element's rho is reflectance times the texture's mean over the
    // element (polygons with texture coordinates only); null: reflectance alone.
    std::shared_ptr<const Texture> texture = nullptr;
};

// One planar convex polygon of the input, as loaded (non-planar and non-convex input
// polygons are split into triangles by the loader, with a warning).
struct InputPolygon {
    std::vector<Vec3> vertices;  // counter-clockwise seen from the front
    int surface = 0;             // index into Scene::surfaces
    SourceLocation where;        // the face's line in its file
    std::vector<glm::dvec2> texcoords{};  // (u, v) per vertex, only when its surface has a texture; else empty
};

struct Camera {
    Vec3 position{0.0};
    Vec3 look_at{0.0, 0.0, 1.0};
    Vec3 up{0.0, 1.0, 0.0};
    double vertical_fov_degrees = 40.0;
};

// A kernel chosen in a scene file's `pipeline` block, already in the NAME:key=value form.
struct PipelineDefaults {
    std::optional<std::string> mesher, form_factors, solver;
    int mesher_line = 0, form_factors_line = 0, solver_line = 0;  // where in the file (0: unknown)
    // "FILE:LINE: pipeline.STAGE" for an error in one of them (stage: mesher, form_factors, solver).
    std::string where(const std::string& file, const std::string& stage) const {
        const int line = stage == "mesher" ? mesher_line : stage == "solver" ? solver_line : form_factors_line;
        return SourceLocation{file, line}.str() + ": pipeline." + stage;
    }
};

// Exact answers a scene file may carry (its "expected" block), so a test or a student can
// check a kernel against them. Radiosity values hold for the scene's own pipeline mesher;
// surface-to-surface form factors F_{S->T} = sum_{i in S} A_i sum_{j in T} F_ij / A_S
// hold for any mesh.
struct Expected {
    struct SurfaceRadiosity {
        std::string surface;
        Rgb value{0.0};  // area-weighted mean radiosity of the surface's elements
    };
    struct SurfaceFormFactor {
        std::string from, to;
        double value = 0.0;
    };
    std::vector<SurfaceRadiosity> radiosity;
    std::vector<SurfaceFormFactor> form_factors;
    double relative_tolerance = 1e-6;  // for exact kernels
    bool empty() const { return radiosity.empty() && form_factors.empty(); }
};

struct Scene {
    std::string name;             // file stem
    std::string path;             // the file it was read from
    std::string description;      // what it shows and what is known exactly about it
    std::string units;            // length unit of the coordinates, as declared: m, cm, mm, in, ft; "" if not
    std::vector<Surface> surfaces;
    std::vector<InputPolygon> polygons;
    std::optional<Camera> camera;
    PipelineDefaults pipeline;
    Expected expected;
    std::vector<std::string> warnings;
};

// A planar convex element of the mesh: the unknowns of the radiosity system.
struct Element {
    std::vector<int> vertex_ids;  // into Mesh::points, counter-clockwise
    int surface = 0;              // index into Mesh::surfaces (same as the scene's)
    int polygon = 0;              // index of the input polygon it was cut from
    int parent = -1;              // after a refinement: the element of the previous mesh it was cut from (or was); -1 in a first mesh
    Vec3 normal{0.0};             // unit normal (front side)
    Vec3 centroid{0.0};
    double area = 0.0;
    Rgb reflectance{0.0};
    Rgb emission{0.0};            // emitted radiosity B_e
};

// A T-vertex held on the edge it lies on: an adaptive mesh splits an element and leaves its
// neighbour whole, so the children's point `point` lies on the neighbour's edge (a, b) at
// (1 - t) a + t b. Displayed values there are anchored to the edge's, v_point = (1 - t) v_a + t v_b,
// so vertex-interpolated (Gouraud) display has no crack along the edge. Coarsest edges first.
struct Anchor {
    int point = 0, a = 0, b = 0;
    double t = 0.5;
};

// The elements of a scene. Points are shared between elements of one surface, so that
// vertex averaging (Gouraud display) smooths within a surface but not across corners.
struct Mesh {
    std::vector<Surface> surfaces;
    std::vector<InputPolygon> polygons;  // the input polygons the elements were cut from
    std::vector<Vec3> points;
    std::vector<Element> elements;
    std::vector<Anchor> anchors;  // T-vertices (adaptive meshes), applied in order by vertex averaging
    std::vector<std::array<Vec3, 2>> boundaries;  // discontinuity segments, for display (discontinuity mesher)

    std::size_t size() const { return elements.size(); }
    // The element's vertices as positions.
    std::vector<Vec3> polygon(std::size_t id) const {
        std::vector<Vec3> out;
        for (int v : elements[id].vertex_ids) out.push_back(points[v]);
        return out;
    }
};

}  // namespace rad
