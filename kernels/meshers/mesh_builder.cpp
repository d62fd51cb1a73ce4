#include "meshers/mesh_builder.h"

#include <cmath>

#include "core/geometry.h"
#include "scene/texture.h"

namespace rad {

MeshBuilder::MeshBuilder(const Scene& scene) : scene_(scene) {
    mesh_.surfaces = scene.surfaces;
    mesh_.polygons = scene.polygons;
    Vec3 lo(INFINITY), hi(-INFINITY);
    for (const InputPolygon& p : scene.polygons)
        for (const Vec3& v : p.vertices) { lo = glm::min(lo, v); hi = glm::max(hi, v); }
    const double extent = scene.polygons.empty() ? 1.0 : glm::length(hi - lo);
    weld_ = std::max(extent * 1e-9, 1e-300);
    for (const InputPolygon& p : scene.polygons) polygon_normals_.push_back(polygonUnitNormal(p.vertices));
}

int MeshBuilder::point(int polygon, const Vec3& position) {
    // Quantise to the weld distance; points closer than that on one surface merge when their
    // polygons' planes meet at less than the crease angle.
    const int surface = scene_.polygons[std::size_t(polygon)].surface;
    const Vec3& normal = polygon_normals_[std::size_t(polygon)];
    const auto key = std::make_tuple(surface, std::llround(position.x / weld_),
                                     std::llround(position.y / weld_), std::llround(position.z / weld_));
    static const double crease_cosine = std::cos(kCreaseDegrees * 3.14159265358979323846 / 180.0);
    auto& here = welded_[key];
    for (const auto& [id, other_normal] : here)
        if (glm::dot(normal, other_normal) >= crease_cosine) return id;
    here.emplace_back(int(mesh_.points.size()), normal);
    mesh_.points.push_back(position);
    return here.back().first;
}

void MeshBuilder::element(const std::vector<int>& vertex_ids, int polygon) {
    const InputPolygon& source = scene_.polygons[std::size_t(polygon)];
    const Surface& surface = scene_.surfaces[std::size_t(source.surface)];
    Element e;
    e.vertex_ids = vertex_ids;
    e.surface = source.surface;
    e.polygon = polygon;
    std::vector<Vec3> corners;
    for (int v : vertex_ids) corners.push_back(mesh_.points[std::size_t(v)]);
    e.normal = polygonUnitNormal(source.vertices);  // the input polygon's plane
    e.area = polygonArea(corners);
    e.centroid = polygonCentroid(corners);
    e.reflectance = elementReflectance(surface, source, corners);  // rho, or Kd x the mean texture (map_Kd)
    e.emission = surface.emitted_radiosity;
    if (e.area <= 0.0) return;  // a degenerate sliver of the grid carries nothing
    mesh_.elements.push_back(std::move(e));
}

}  // namespace rad
