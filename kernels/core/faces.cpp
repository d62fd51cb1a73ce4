// The faces of core/faces.h: a union-find over each surface's input polygons, joining
// neighbours (a shared vertex) that lie in one plane.
#include "core/faces.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "core/geometry.h"

namespace rad {

namespace {

constexpr double kVertexTolerance = 1e-9;   // of the scene's size: one vertex
constexpr double kPlaneTolerance = 1e-2;    // of the scene's size: one plane's offset
constexpr double kNormalTolerance = 0.02;   // radians between two polygons' normals

struct UnionFind {
    std::vector<int> parent;
    explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
    int find(int a) {
        while (parent[std::size_t(a)] != a) a = parent[std::size_t(a)] = parent[std::size_t(parent[std::size_t(a)])];
        return a;
    }
    void join(int a, int b) {
        a = find(a), b = find(b);
        if (a != b) parent[std::size_t(std::max(a, b))] = std::min(a, b);  // the smaller index is the root
    }
};

// Grid cells of side `cell` holding the polygons that have a vertex there.
struct CellKey {
    long long x, y, z;
    bool operator==(const CellKey&) const = default;
};
struct CellHash {
    std::size_t operator()(const CellKey& k) const {
        return std::size_t(k.x * 73856093LL ^ k.y * 19349663LL ^ k.z * 83492791LL);
    }
};

std::string axisName(const Vec3& normal) {
    static const char* const names[3][2] = {{"+x", "-x"}, {"+y", "-y"}, {"+z", "-z"}};
    for (int axis = 0; axis < 3; ++axis)
        if (std::abs(normal[axis]) > 0.9) return names[axis][normal[axis] > 0.0 ? 0 : 1];
    return "";
}

}  // namespace

SurfaceFaces findFaces(const std::vector<Surface>& surfaces, const std::vector<InputPolygon>& polygons) {
    Vec3 low(INFINITY), high(-INFINITY);
    for (const InputPolygon& p : polygons)
        for (const Vec3& v : p.vertices) low = glm::min(low, v), high = glm::max(high, v);
    const double size = polygons.empty() ? 1.0 : std::max(glm::length(high - low), 1e-300);
    const double vertex_tolerance = kVertexTolerance * size, plane_tolerance = kPlaneTolerance * size;
    const double cos_tolerance = std::cos(kNormalTolerance);

    std::vector<Vec3> normals(polygons.size());
    for (std::size_t k = 0; k < polygons.size(); ++k) normals[k] = polygonUnitNormal(polygons[k].vertices);
    auto coplanar = [&](std::size_t a, std::size_t b) {
        if (glm::dot(normals[a], normals[b]) < cos_tolerance) return false;
        return std::abs(glm::dot(normals[a], polygons[b].vertices.front() - polygons[a].vertices.front())) <=
               plane_tolerance;
    };

    // Join coplanar polygons of one surface that share a vertex: each vertex is compared with
    // the vertices already seen in its grid cell and the 26 around it.
    UnionFind sets(polygons.size());
    const double cell = 4.0 * vertex_tolerance;
    struct Seen { Vec3 position; std::size_t polygon; };
    std::unordered_map<CellKey, std::vector<Seen>, CellHash> grid;
    for (std::size_t k = 0; k < polygons.size(); ++k) {
        for (const Vec3& v : polygons[k].vertices) {
            const CellKey key{std::llround((v.x - low.x) / cell), std::llround((v.y - low.y) / cell),
                              std::llround((v.z - low.z) / cell)};
            for (long long dx = -1; dx <= 1; ++dx)
                for (long long dy = -1; dy <= 1; ++dy)
                    for (long long dz = -1; dz <= 1; ++dz) {
                        const auto found = grid.find({key.x + dx, key.y + dy, key.z + dz});
                        if (found == grid.end()) continue;
                        for (const Seen& seen : found->second)
                            if (seen.polygon != k && polygons[seen.polygon].surface == polygons[k].surface &&
                                glm::length(seen.position - v) <= vertex_tolerance && coplanar(seen.polygon, k))
                                sets.join(int(seen.polygon), int(k));
                    }
            grid[key].push_back({v, k});
        }
    }

    // Faces in the order of their first polygon, grouped by surface.
    std::vector<std::vector<int>> members_of(polygons.size());
    for (std::size_t k = 0; k < polygons.size(); ++k) members_of[std::size_t(sets.find(int(k)))].push_back(int(k));
    std::vector<std::vector<std::vector<int>>> by_surface(surfaces.size());
    for (std::vector<int>& members : members_of)
        if (!members.empty()) by_surface[std::size_t(polygons[std::size_t(members.front())].surface)].push_back(members);

    SurfaceFaces out;
    out.face_of_polygon.assign(polygons.size(), -1);
    for (std::size_t s = 0; s < surfaces.size(); ++s) {
        std::vector<std::vector<int>>& groups = by_surface[s];
        if (groups.size() > kMaxFacesPerSurface || groups.size() == 1) {  // one face, named like the surface
            std::vector<int> all;
            for (const std::vector<int>& g : groups) all.insert(all.end(), g.begin(), g.end());
            std::sort(all.begin(), all.end());
            groups.assign(1, all);
        }
        std::vector<std::string> taken;
        for (std::size_t k = 0; k < groups.size(); ++k) {
            Face face;
            face.surface = int(s);
            face.polygons = groups[k];
            Vec3 weighted(0.0);
            for (int p : face.polygons) weighted += newellNormal(polygons[std::size_t(p)].vertices) * 0.5;
            for (int p : face.polygons) face.area += polygonArea(polygons[std::size_t(p)].vertices);
            const double length = glm::length(weighted);
            face.normal = length > 0.0 ? weighted / length : Vec3(0.0);
            if (groups.size() == 1) {
                face.name = surfaces[s].name;
            } else {
                std::string suffix = axisName(face.normal);
                const std::string numbered = "#" + std::to_string(k + 1);
                if (suffix.empty() || std::find(taken.begin(), taken.end(), suffix) != taken.end())
                    suffix = suffix.empty() ? numbered : suffix + numbered;
                taken.push_back(suffix);
                face.name = surfaces[s].name + "/" + suffix;
            }
            for (int p : face.polygons) out.face_of_polygon[std::size_t(p)] = int(out.faces.size());
            out.faces.push_back(std::move(face));
        }
    }
    return out;
}

}  // namespace rad
