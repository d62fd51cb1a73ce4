#include "core/geometry.h"

#include <algorithm>
#include <cmath>

namespace rad {

Vec3 newellNormal(const std::vector<Vec3>& p) {
    // Relative to the first vertex, so small polygons far from the origin keep precision:
    // sum_i (v_i - v_0) x (v_i+1 - v_0) = 2 * area * normal.
    Vec3 n(0.0);
    for (std::size_t i = 1; i + 1 < p.size(); ++i) n += glm::cross(p[i] - p[0], p[i + 1] - p[0]);
    return n;
}

double polygonArea(const std::vector<Vec3>& p) { return 0.5 * glm::length(newellNormal(p)); }

Vec3 polygonUnitNormal(const std::vector<Vec3>& p) {
    const Vec3 n = newellNormal(p);
    const double len = glm::length(n);
    return len > 0.0 ? n / len : Vec3(0.0);
}

Vec3 polygonCentroid(const std::vector<Vec3>& p) {
    // Fan of triangles from the first vertex, each weighted by its signed area.
    const Vec3 n = polygonUnitNormal(p);
    Vec3 sum(0.0);
    double total = 0.0;
    for (std::size_t i = 1; i + 1 < p.size(); ++i) {
        const double a = 0.5 * glm::dot(glm::cross(p[i] - p[0], p[i + 1] - p[0]), n);
        sum += a * (p[0] + p[i] + p[i + 1]) / 3.0;
        total += a;
    }
    if (total == 0.0) {
        Vec3 mean(0.0);
        for (const Vec3& v : p) mean += v;
        return mean / double(std::max<std::size_t>(p.size(), 1));
    }
    return sum / total;
}

double polygonDiameter(const std::vector<Vec3>& p) {
    double d = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i)
        for (std::size_t j = i + 1; j < p.size(); ++j) d = std::max(d, glm::length(p[i] - p[j]));
    return d;
}

bool anyVertexInFront(const std::vector<Vec3>& polygon, const Vec3& point, const Vec3& normal) {
    for (const Vec3& v : polygon)
        if (glm::dot(normal, v - point) > 0.0) return true;
    return false;
}

double nonPlanarity(const std::vector<Vec3>& p) {
    if (p.size() <= 3) return 0.0;
    const Vec3 n = polygonUnitNormal(p);
    Vec3 mean(0.0);
    for (const Vec3& v : p) mean += v;
    mean /= double(p.size());
    double worst = 0.0;
    for (const Vec3& v : p) worst = std::max(worst, std::abs(glm::dot(v - mean, n)));
    const double diameter = polygonDiameter(p);
    return diameter > 0.0 ? worst / diameter : 0.0;
}

bool isConvex(const std::vector<Vec3>& p) {
    const Vec3 n = newellNormal(p);
    const std::size_t count = p.size();
    for (std::size_t i = 0; i < count; ++i) {
        const Vec3& a = p[i];
        const Vec3& b = p[(i + 1) % count];
        const Vec3& c = p[(i + 2) % count];
        if (glm::dot(glm::cross(b - a, c - b), n) < 0.0) return false;
    }
    return true;
}

std::vector<Vec3> clipToHalfSpace(const std::vector<Vec3>& polygon, const Vec3& plane_point,
                                  const Vec3& plane_normal) {
    std::vector<Vec3> out;
    const std::size_t count = polygon.size();
    for (std::size_t i = 0; i < count; ++i) {
        const Vec3& a = polygon[i];
        const Vec3& b = polygon[(i + 1) % count];
        const double da = glm::dot(plane_normal, a - plane_point);
        const double db = glm::dot(plane_normal, b - plane_point);
        if (da >= 0.0) out.push_back(a);
        if ((da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0)) {  // a strict crossing only
            const double t = da / (da - db);  // where the edge crosses the plane
            out.push_back(a + t * (b - a));
        }
    }
    return out;
}

std::vector<std::array<int, 3>> triangulate(const std::vector<Vec3>& polygon) {
    std::vector<std::array<int, 3>> triangles;
    const Vec3 n = newellNormal(polygon);
    std::vector<int> remaining(polygon.size());
    for (std::size_t i = 0; i < polygon.size(); ++i) remaining[i] = int(i);

    auto pointInTriangle = [&](const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
        return glm::dot(glm::cross(b - a, q - a), n) >= 0.0 &&
               glm::dot(glm::cross(c - b, q - b), n) >= 0.0 &&
               glm::dot(glm::cross(a - c, q - c), n) >= 0.0;
    };
    std::size_t guard = 0;
    while (remaining.size() > 3 && guard++ < polygon.size() * polygon.size()) {
        bool clipped = false;
        for (std::size_t k = 0; k < remaining.size(); ++k) {
            const int ia = remaining[(k + remaining.size() - 1) % remaining.size()];
            const int ib = remaining[k];
            const int ic = remaining[(k + 1) % remaining.size()];
            const Vec3 &a = polygon[ia], &b = polygon[ib], &c = polygon[ic];
            if (glm::dot(glm::cross(b - a, c - b), n) <= 0.0) continue;  // reflex vertex
            bool ear = true;
            for (int other : remaining) {
                if (other == ia || other == ib || other == ic) continue;
                if (pointInTriangle(polygon[other], a, b, c)) { ear = false; break; }
            }
            if (!ear) continue;
            triangles.push_back({ia, ib, ic});
            remaining.erase(remaining.begin() + long(k));
            clipped = true;
            break;
        }
        if (!clipped) break;  // degenerate input: fall back to a fan below
    }
    if (remaining.size() == 3) {
        triangles.push_back({remaining[0], remaining[1], remaining[2]});
    } else {
        for (std::size_t k = 1; k + 1 < remaining.size(); ++k)
            triangles.push_back({remaining[0], remaining[k], remaining[k + 1]});
    }
    return triangles;
}

}  // namespace rad
