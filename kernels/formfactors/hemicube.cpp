// hemicube: form factors with occlusion by z-buffer rasterisation onto a hemicube
// (Cohen & Greenberg, "The hemi-cube: a radiosity solution for complex environments",
// SIGGRAPH 1985; Cohen & Wallace, "Radiosity and Realistic Image Synthesis", 1993, ch. 4).
//
// What: row i of F, F_ij = the part of the hemisphere above element i's centroid, weighted
// by cos(theta) / pi, in which element j is the nearest surface. Occluders are seen.
//
// Parameters: resolution N (even, [8, 4096], default 128): the top face has N x N pixels,
// each of the four side faces N x N/2 (3 N^2 pixels: 8 bytes each per row in flight, plus a
// shared 4-byte delta form factor table). touching (hemicube | exact, default exact): with
// exact, the elements that share a vertex position with i, lie in another plane, and whose input
// polygons no third polygon can come between (core/occlusion.h) take the exact F_ij
// (core/form_factor_math.h), and the row's other entries are scaled by
// (covered - sum F_exact) / (covered - sum F_hemicube), so the row keeps the hemicube's total.
// Shooting uses a row as a column (F_ji = F_ij A_i / A_j), right per element only for reciprocal
// rows; on the closed furnace (rho 0.5) Southwell is off per element by 1.97% on hemicube rows
// (default mesh), 0.54% with touching=exact (adaptive 0.86%, discontinuity 0.63%; rho 0.99:
// 5.3% -> 1.45-2.14%); gathering stays exact either way; on the Cornell box's discontinuity
// mesh Gauss-Seidel's worst face 6.4% -> 4.1%. Its cost: on the teapot box (6,729 elements) the
// form factors take 10.4 s instead of 4.2 s (30,239 exact pairs, and the occlusion rows of every
// polygon that has one) for the same error (worst face 0.72%); touching=hemicube is the fast
// choice there. Neighbours folded by less than 10 degrees (a tessellated curved surface) keep
// their hemicube F.
// reciprocal_emitters (default true): where the lights
// are small (at most 10% of the scene's area), F_ij to an emitting element j is A_j F_ji / A_i
// from j's own row when j, projected towards i, is the smaller of the two (section "Reciprocal
// emitter columns" below), so that gathering receives the direct light as shooting does.
//
// What the defaults give (Cornell box, block faces apart, against its path-traced reference,
// `bench_methods --short --scenes cornell_box`): uniform mesher (1,988 elements) + Gauss-Seidel
// worst face 10.5% (short_block/-z), mean face error 0.77% (1.01% gathering the light);
// + Southwell 7.7%, 0.68%. Discontinuity (803) + Gauss-Seidel 6.4%, 0.76% (1.74% gathering the
// light); + Southwell 3.4%, 0.62%. Adaptive (3,182) + Gauss-Seidel 3.0%, 0.44%. The worst face
// is the short block's dark front face, whose bottom row touches the floor's contact shadow; at
// N = 512 it is 4.7% (discontinuity). A furnace (every element emits) keeps the gathered rows:
// gathering exact to 1e-7.

// Method, per row i:
//  * a unit hemicube at the centroid c of i, aligned with its normal n and a stable tangent
//    frame (u = the normalised cross product of n with the coordinate axis least aligned
//    with it, v = n x u);
//  * every other element is taken to that frame (each mesh point once per row); groups of up
//    to 64 consecutive elements of one input polygon are culled first with a bounding
//    sphere (below the horizon, or outside a face's frustum), and a whole group lying in
//    the plane of c is skipped;
//  * per element and face: outcodes against the face's frustum (four side planes and a
//    near plane at 1e-9 of i's size) reject the face or say which planes to clip against
//    (Sutherland-Hodgman in 3D, each intersection computed from the inside vertex, so two
//    elements sharing an edge get bit-identical clipped vertices);
//  * projection to the face, vertices snapped to 1/256 pixel, and a watertight rasteriser:
//    integer edge functions stepped incrementally, sampled at pixel centres, ties resolved
//    by a top-left rule (a pixel centre on an edge shared by two elements is drawn by
//    exactly one);
//  * z-buffer on 1/depth, which is affine in screen space and computed from the element's
//    plane (perspective-correct, not interpolated from clipped vertices);
//  * one-sidedness: an element whose front faces c is drawn with its id; one whose back faces
//    c is drawn as an occluder with id kHemicubeBackFace: it hides what lies behind it but
//    its pixels count for no F_ij (the light that reaches the back of a one-sided surface is
//    absorbed). A closed scene shows no back faces; an open plate seen from behind blocks;
//    elements seen edge-on (c in their plane) are not drawn;
//  * F_ij = sum of the delta form factors of the pixels showing j. The delta form factors
//    are the exact integrals of cos(theta) / (pi r^2) over each pixel (closed forms of the
//    differential-area-to-rectangle form factor at the pixel corners, differenced), so they
//    sum to 1 over the five faces; the classical midpoint values dA / (pi (x^2+y^2+1)^2)
//    (top) and z dA / (pi (y^2+z^2+1)^2) (sides) are their first-order approximation
//    (hemicubeMidpointDeltaFormFactor).
// Rows are independent; each call takes its own buffers from a pool (thread-safe, no
// allocation per row once warm). Results do not depend on the thread count.
//
// Assumptions and errors (Cohen & Wallace 4.9 and 4.10):
//  * proximity: F_ij is the form factor from the centroid of i (point-to-area), not the
//    area average. For opposed unit squares at distance 1 it converges to 0.2394564705,
//    not the area-to-area 0.1998248957 (+19.8%); elements must be small against their
//    distances (mesh finer near contact, e.g. where walls meet). Hence A_i F_ij = A_j F_ji
//    only approximately;
//  * visibility is sampled from the centroid only: a blocker that hides j from c but not
//    from the rest of i gives an all-or-nothing shadow;
//  * aliasing: an element smaller than a pixel in projection can get F_ij = 0 or a whole
//    pixel too much; errors fall roughly as 1/N per element, and cancel in sums;
//  * rows sum to 1 in a closed scene up to pixels that fall in cracks between elements
//    that do not share vertices (T-junctions).
#include "formfactors/hemicube.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>

#include "core/errors.h"
#include "core/form_factor_math.h"
#include "core/occlusion.h"

#include <tbb/parallel_for.h>

namespace rad {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kSubpixelBits = 8;
constexpr std::int64_t kSubpixel = std::int64_t(1) << kSubpixelBits;
constexpr std::size_t kGroupSize = 64;

// The five faces in the element's frame (x, y, z) = (u, v, n): face coordinates
// (a, b, w) = (sa x[ia], sb x[ib], sw x[iw]); w is the depth along the face's axis.
struct FaceAxes {
    int ia, ib, iw;
    double sa, sb, sw;
    bool top;
};
constexpr FaceAxes kFaces[5] = {
    {0, 1, 2, 1.0, 1.0, 1.0, true},     // top: w = z
    {1, 2, 0, 1.0, 1.0, 1.0, false},    // u = +1
    {1, 2, 0, -1.0, 1.0, -1.0, false},  // u = -1
    {0, 2, 1, -1.0, 1.0, 1.0, false},   // v = +1
    {0, 2, 1, 1.0, 1.0, -1.0, false},   // v = -1
};

struct P3 {
    double a, b, w;
};

// The five frustum planes of a face, as values >= 0 inside: w - a, w + a, w - b,
// (top: w + b | side: b), w - near.
inline double planeValue(int plane, bool top, const P3& p, double near) {
    switch (plane) {
        case 0: return p.w - p.a;
        case 1: return p.w + p.a;
        case 2: return p.w - p.b;
        case 3: return top ? p.w + p.b : p.b;
        default: return p.w - near;
    }
}

inline unsigned outcode(bool top, const P3& p, double near) {
    unsigned code = 0;
    for (int k = 0; k < 5; ++k)
        if (planeValue(k, top, p, near) < 0.0) code |= 1u << k;
    return code;
}

inline P3 toFace(const FaceAxes& f, const double* x) {
    return {f.sa * x[f.ia], f.sb * x[f.ib], f.sw * x[f.iw]};
}

// Differential area at the origin facing +z to the rectangle [0, x] x [0, y] at z = 1
// (odd in x and in y).
double topCorner(double x, double y) {
    const double sx = std::sqrt(1.0 + x * x), sy = std::sqrt(1.0 + y * y);
    return (x / sx * std::atan(y / sx) + y / sy * std::atan(x / sy)) / (2.0 * kPi);
}
// Differential area at the origin facing +z to the rectangle y' in [0, y], z' in [0, z] of
// the plane x = 1 (odd in y, z >= 0).
double sideCorner(double y, double z) {
    const double sz = std::sqrt(1.0 + z * z);
    return (std::atan(y) - std::atan(y / sz) / sz) / (2.0 * kPi);
}

std::shared_ptr<const HemicubeDeltaTable> buildDeltaTable(int n) {
    auto table = std::make_shared<HemicubeDeltaTable>();
    table->resolution = n;
    const int half = n / 2;
    std::vector<double> coord(n + 1);  // pixel edges over [-1, 1]
    for (int k = 0; k <= n; ++k) coord[k] = double(k - half) / half;
    {
        std::vector<double> g(std::size_t(n + 1) * (n + 1));
        for (int r = 0; r <= n; ++r)
            for (int c = 0; c <= n; ++c) g[std::size_t(r) * (n + 1) + c] = topCorner(coord[c], coord[r]);
        std::vector<float>& out = table->face[0];
        out.resize(std::size_t(n) * n);
        for (int r = 0; r < n; ++r)
            for (int c = 0; c < n; ++c) {
                const auto at = [&](int rr, int cc) { return g[std::size_t(rr) * (n + 1) + cc]; };
                out[std::size_t(r) * n + c] = float(at(r + 1, c + 1) - at(r + 1, c) - at(r, c + 1) + at(r, c));
            }
    }
    {
        std::vector<double> g(std::size_t(half + 1) * (n + 1));
        for (int r = 0; r <= half; ++r)
            for (int c = 0; c <= n; ++c) g[std::size_t(r) * (n + 1) + c] = sideCorner(coord[c], double(r) / half);
        std::vector<float> side(std::size_t(half) * n);
        for (int r = 0; r < half; ++r)
            for (int c = 0; c < n; ++c) {
                const auto at = [&](int rr, int cc) { return g[std::size_t(rr) * (n + 1) + cc]; };
                side[std::size_t(r) * n + c] = float(at(r + 1, c + 1) - at(r + 1, c) - at(r, c + 1) + at(r, c));
            }
        for (int f = 1; f < 5; ++f) table->face[f] = side;
    }
    return table;
}

void checkResolution(std::int64_t n) {
    if (n < 8 || n > 4096 || n % 2 != 0)
        throw UserError("hemicube: resolution must be an even integer in [8, 4096], not " + std::to_string(n));
}

// Round half up (the values are small and finite; no libm call).
inline std::int64_t roundToInt(double x) {
    const double t = x + 0.5;
    std::int64_t k = std::int64_t(t);
    return k - (double(k) > t ? 1 : 0);
}

// The pixel loop of one convex polygon with M edges (M = 0: any count m): edge values are
// >= 0 inside, so a pixel is inside iff the OR of them is non-negative.
template <int M>
void scanPolygon(int m, const std::int64_t* e_row_in, const std::int64_t* step_x_in, const std::int64_t* step_y_in,
                 std::int64_t* scratch, int col0, int col1, int row0, int row1, double d0, double da, double db,
                 int width, int id, float* depth, int* item) {
    // Fixed M: local copies the compiler keeps in registers; M = 0: the caller's buffers.
    constexpr int L = M > 0 ? M : 1;
    std::int64_t local_row[L], local_x[L], local_y[L], local_e[L];
    const int count = M > 0 ? M : m;
    std::int64_t* e_row = M > 0 ? local_row : scratch;
    std::int64_t* step_x = M > 0 ? local_x : scratch + m;
    std::int64_t* step_y = M > 0 ? local_y : scratch + 2 * m;
    std::int64_t* e = M > 0 ? local_e : scratch + 3 * m;
    for (int k = 0; k < count; ++k) {
        e_row[k] = e_row_in[k];
        step_x[k] = step_x_in[k];
        step_y[k] = step_y_in[k];
    }
    const float fda = float(da);
    for (int row = row0; row <= row1; ++row) {
        for (int k = 0; k < count; ++k) e[k] = e_row[k];
        float inv = float(d0 + db * (row + 0.5) + da * (col0 + 0.5));
        bool entered = false;
        float* depth_row = depth + std::size_t(row) * width;
        int* item_row = item + std::size_t(row) * width;
        for (int col = col0; col <= col1; ++col) {
            std::int64_t any = e[0];
            for (int k = 1; k < count; ++k) any |= e[k];
            if (any >= 0) {
                entered = true;
                if (inv > depth_row[col]) {
                    depth_row[col] = inv;
                    item_row[col] = id;
                }
            } else if (entered) {
                break;  // convex: the span is over
            }
            for (int k = 0; k < count; ++k) e[k] += step_x[k];
            inv += fda;
        }
        for (int k = 0; k < count; ++k) e_row[k] += step_y[k];
    }
}

std::int64_t floorDiv(std::int64_t a, std::int64_t b) {  // b > 0
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

}  // namespace

std::shared_ptr<const HemicubeDeltaTable> hemicubeDeltaTable(int resolution) {
    checkResolution(resolution);
    static std::mutex mutex;
    static std::map<int, std::weak_ptr<const HemicubeDeltaTable>> cache;
    std::lock_guard<std::mutex> lock(mutex);
    if (auto existing = cache[resolution].lock()) return existing;
    auto table = buildDeltaTable(resolution);
    cache[resolution] = table;
    return table;
}

double hemicubeMidpointDeltaFormFactor(int face, int col, int row, int resolution) {
    const double half = resolution / 2;
    const double dA = 1.0 / (half * half);
    const double a = (col + 0.5) / half - 1.0;
    if (face == 0) {
        const double b = (row + 0.5) / half - 1.0, s = a * a + b * b + 1.0;
        return dA / (kPi * s * s);
    }
    const double z = (row + 0.5) / half, s = a * a + z * z + 1.0;
    return z * dA / (kPi * s * s);
}

// ------------------------------------------------------------------------------------------
struct HemicubeFormFactors::Impl {
    struct Group {
        std::vector<int> elements, points;
        Vec3 center{0.0};
        double radius = 0.0;
        bool planar = false;
        Vec3 normal{0.0};
        double offset = 0.0;  // plane: dot(normal, x) = offset
    };

    // Per-call buffers: transformed points, clip buffers, z-buffer and item buffer per face.
    struct Scratch {
        std::vector<double> local;      // 3 per mesh point
        std::vector<unsigned> codes;    // per mesh point: 5 outcode bits per face
        std::vector<P3> clip_a, clip_b;
        std::vector<std::int64_t> ints;  // snapped vertices and edge functions (6 per vertex)
        std::array<std::vector<float>, 5> depth;
        std::array<std::vector<int>, 5> item;
    };

    int n = 0;
    std::shared_ptr<const HemicubeDeltaTable> table;
    std::vector<Vec3> points;
    std::vector<int> vertex_offset, vertex_ids;  // element k: vertex_ids[offset[k] .. offset[k+1])
    std::vector<Vec3> normals, centroids;
    std::vector<double> sizes;                   // sqrt(area)
    std::vector<Group> groups;
    std::size_t max_vertices = 0;
    double plane_tolerance = 0.0;

    mutable std::mutex pool_mutex;
    mutable std::vector<std::unique_ptr<Scratch>> pool;

    mutable std::atomic<long> rows{0}, draws{0}, exact_touching{0};
    // touching=exact: per element, the elements that share a vertex position with it, do not lie
    // in its plane, and that no third polygon can come between.
    std::vector<std::vector<int>> touching;
    // Reciprocal emitter columns (prepareReciprocalEmitters): the emitting elements, their
    // rows, and every element's area.
    std::vector<std::size_t> emitters;
    std::vector<std::vector<double>> emitter_rows;
    std::vector<double> areas;
    mutable std::atomic<double> back_face_fraction{0.0}, covered_fraction{0.0};

    int faceWidth(int) const { return n; }
    int faceHeight(int f) const { return f == 0 ? n : n / 2; }

    std::unique_ptr<Scratch> acquire() const {
        {
            std::lock_guard<std::mutex> lock(pool_mutex);
            if (!pool.empty()) {
                auto s = std::move(pool.back());
                pool.pop_back();
                return s;
            }
        }
        auto s = std::make_unique<Scratch>();
        s->local.resize(points.size() * 3);
        s->codes.resize(points.size());
        s->clip_a.resize(max_vertices + 8);
        s->clip_b.resize(max_vertices + 8);
        s->ints.resize(10 * (max_vertices + 8));
        for (int f = 0; f < 5; ++f) {
            s->depth[f].resize(std::size_t(faceWidth(f)) * faceHeight(f));
            s->item[f].resize(std::size_t(faceWidth(f)) * faceHeight(f));
        }
        return s;
    }
    void release(std::unique_ptr<Scratch> s) const {
        std::lock_guard<std::mutex> lock(pool_mutex);
        pool.push_back(std::move(s));
    }

    static void frame(const Vec3& normal, Vec3& u, Vec3& v) {
        const Vec3 a = std::abs(normal.x) <= std::abs(normal.y) && std::abs(normal.x) <= std::abs(normal.z)
                           ? Vec3(1, 0, 0)
                           : std::abs(normal.y) <= std::abs(normal.z) ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
        u = glm::normalize(glm::cross(normal, a));
        v = glm::cross(normal, u);
    }

    void prepare(const Mesh& mesh) {
        points = mesh.points;
        const std::size_t count = mesh.size();
        vertex_offset.assign(1, 0);
        vertex_ids.clear();
        normals.clear();
        centroids.clear();
        sizes.clear();
        max_vertices = 0;
        Vec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
        for (const Vec3& p : points) {
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
        const double extent = points.empty() ? 1.0 : glm::length(hi - lo);
        plane_tolerance = 1e-12 * extent;
        for (const Element& e : mesh.elements) {
            for (int id : e.vertex_ids) vertex_ids.push_back(id);
            vertex_offset.push_back(int(vertex_ids.size()));
            max_vertices = std::max(max_vertices, e.vertex_ids.size());
            normals.push_back(e.normal);
            centroids.push_back(e.centroid);
            sizes.push_back(std::sqrt(std::max(e.area, 0.0)));
        }
        // Groups: runs of at most kGroupSize consecutive elements of one input polygon.
        groups.clear();
        for (std::size_t k = 0; k < count;) {
            Group g;
            const int polygon = mesh.elements[k].polygon;
            while (k < count && mesh.elements[k].polygon == polygon && g.elements.size() < kGroupSize)
                g.elements.push_back(int(k++));
            std::vector<int> ids;
            for (int e : g.elements)
                for (int v = vertex_offset[e]; v < vertex_offset[e + 1]; ++v) ids.push_back(vertex_ids[v]);
            std::sort(ids.begin(), ids.end());
            ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
            g.points = ids;
            Vec3 glo(std::numeric_limits<double>::max()), ghi(-std::numeric_limits<double>::max());
            for (int id : ids) {
                glo = glm::min(glo, points[id]);
                ghi = glm::max(ghi, points[id]);
            }
            g.center = 0.5 * (glo + ghi);
            for (int id : ids) g.radius = std::max(g.radius, glm::length(points[id] - g.center));
            g.radius *= 1.0 + 1e-9;
            g.normal = mesh.elements[g.elements.front()].normal;
            g.offset = glm::dot(g.normal, points[ids.front()]);
            g.planar = true;
            for (int e : g.elements)
                if (glm::length(mesh.elements[e].normal - g.normal) > 1e-12) g.planar = false;
            for (int id : ids)
                if (std::abs(glm::dot(g.normal, points[id]) - g.offset) > plane_tolerance) g.planar = false;
            groups.push_back(std::move(g));
        }
        table = hemicubeDeltaTable(n);
    }

    // Rasterise one convex polygon (face coordinates, already clipped) into face f.
    void draw(const P3* poly, int count, int f, int id, const P3& plane_normal, double h, Scratch& s) const {
        const FaceAxes& axes = kFaces[f];
        const int width = faceWidth(f), height = faceHeight(f);
        const double half = n / 2;
        const double off = axes.top ? 1.0 : 0.0;
        const std::size_t cap = max_vertices + 8;
        std::int64_t* X = s.ints.data();
        std::int64_t* Y = X + cap;
        std::int64_t* e_row = Y + cap;
        std::int64_t* step_x = e_row + cap;
        std::int64_t* step_y = step_x + cap;
        std::int64_t* e = step_y + cap;  // 4 * cap: the generic pixel loop's copies
        int m = 0;
        for (int k = 0; k < count; ++k) {
            const double iw = 1.0 / poly[k].w;
            const std::int64_t x = roundToInt((poly[k].a * iw + 1.0) * half * double(kSubpixel));
            const std::int64_t y = roundToInt((poly[k].b * iw + off) * half * double(kSubpixel));
            if (m > 0 && X[m - 1] == x && Y[m - 1] == y) continue;
            X[m] = x;
            Y[m] = y;
            ++m;
        }
        while (m > 1 && X[m - 1] == X[0] && Y[m - 1] == Y[0]) --m;
        if (m < 3) return;
        std::int64_t area2 = 0;
        for (int k = 0; k < m; ++k) {
            const int k1 = k + 1 == m ? 0 : k + 1;
            area2 += X[k] * Y[k1] - X[k1] * Y[k];
        }
        if (area2 == 0) return;
        if (area2 < 0) {
            std::reverse(X, X + m);
            std::reverse(Y, Y + m);
        }
        std::int64_t xmin = X[0], xmax = X[0], ymin = Y[0], ymax = Y[0];
        for (int k = 1; k < m; ++k) {
            xmin = std::min(xmin, X[k]);
            xmax = std::max(xmax, X[k]);
            ymin = std::min(ymin, Y[k]);
            ymax = std::max(ymax, Y[k]);
        }
        const std::int64_t c = kSubpixel / 2;  // pixel centre offset
        const int col0 = int(std::max<std::int64_t>(0, floorDiv(xmin - c + kSubpixel - 1, kSubpixel)));
        const int col1 = int(std::min<std::int64_t>(width - 1, floorDiv(xmax - c, kSubpixel)));
        const int row0 = int(std::max<std::int64_t>(0, floorDiv(ymin - c + kSubpixel - 1, kSubpixel)));
        const int row1 = int(std::min<std::int64_t>(height - 1, floorDiv(ymax - c, kSubpixel)));
        if (col0 > col1 || row0 > row1) return;
        // Edge functions E_k(p) = dx (py - Y_k) - dy (px - X_k) > 0 inside (counter-clockwise);
        // a centre on an edge is inside iff dy < 0 or (dy == 0 and dx > 0), i.e. as if sampled
        // at p + delta (1, epsilon): consistent for every pair of neighbours.
        const std::int64_t px0 = std::int64_t(col0) * kSubpixel + c, py0 = std::int64_t(row0) * kSubpixel + c;
        for (int k = 0; k < m; ++k) {
            const int k1 = k + 1 == m ? 0 : k + 1;
            const std::int64_t dx = X[k1] - X[k], dy = Y[k1] - Y[k];
            const bool owned = dy < 0 || (dy == 0 && dx > 0);
            e_row[k] = dx * (py0 - Y[k]) - dy * (px0 - X[k]) - (owned ? 0 : 1);  // inside: >= 0
            step_x[k] = -dy * kSubpixel;
            step_y[k] = dx * kSubpixel;
        }
        // 1/depth = (n . (a', b', 1)) / h with a' = sx / half - 1, b' = sy / half - off.
        const double ih = 1.0 / h;
        const double da = plane_normal.a * ih / half, db = plane_normal.b * ih / half;
        const double d0 = (plane_normal.w - plane_normal.a - plane_normal.b * off) * ih;
        float* depth = s.depth[f].data();
        int* item = s.item[f].data();
        switch (m) {
            case 3: scanPolygon<3>(m, e_row, step_x, step_y, e, col0, col1, row0, row1, d0, da, db, width, id, depth, item); break;
            case 4: scanPolygon<4>(m, e_row, step_x, step_y, e, col0, col1, row0, row1, d0, da, db, width, id, depth, item); break;
            case 5: scanPolygon<5>(m, e_row, step_x, step_y, e, col0, col1, row0, row1, d0, da, db, width, id, depth, item); break;
            default: scanPolygon<0>(m, e_row, step_x, step_y, e, col0, col1, row0, row1, d0, da, db, width, id, depth, item);
        }
    }

    // F_ij for every j: the delta form factors of the pixels showing j, summed into row
    // (row[j] += sum); `back` and `covered` get the parts on back faces and on elements.
    void accumulate(const Scratch& s, std::span<double> row, double& back, double& covered) const {
        for (int f = 0; f < 5; ++f) {
            const int* item = s.item[f].data();
            const float* delta = table->face[f].data();
            const std::size_t pixels = s.item[f].size();
            // Runs of one id are summed in a register (neighbouring pixels mostly show one element).
            std::size_t p = 0;
            while (p < pixels) {
                const int id = item[p];
                double sum = 0.0;
                for (; p < pixels && item[p] == id; ++p) sum += delta[p];
                if (id >= 0) {
                    row[std::size_t(id)] += sum;
                    covered += sum;
                } else if (id == kHemicubeBackFace) {
                    back += sum;
                }
            }
        }
    }

    // Fills s.depth / s.item for element i.
    void rasterise(std::size_t i, Scratch& s) const {
        for (int f = 0; f < 5; ++f) {
            std::fill(s.depth[f].begin(), s.depth[f].end(), 0.0f);
            std::fill(s.item[f].begin(), s.item[f].end(), kHemicubeNothing);
        }
        const Vec3 c = centroids[i], nz = normals[i];
        Vec3 u, v;
        frame(nz, u, v);
        const double near = 1e-9 * std::max(sizes[i], 1e-300);
        const double inv_sqrt2 = 1.0 / std::sqrt(2.0);
        long drawn = 0;
        for (const Group& g : groups) {
            if (g.planar && std::abs(glm::dot(g.normal, c) - g.offset) <= plane_tolerance) continue;
            const Vec3 gc = g.center - c;
            const double gl[3] = {glm::dot(gc, u), glm::dot(gc, v), glm::dot(gc, nz)};
            if (gl[2] < -g.radius) continue;  // below the horizon
            unsigned faces = 0;
            for (int f = 0; f < 5; ++f) {
                const P3 p = toFace(kFaces[f], gl);
                bool out = false;
                for (int k = 0; k < 4 && !out; ++k) {
                    const double scale = (k == 3 && !kFaces[f].top) ? 1.0 : inv_sqrt2;
                    out = planeValue(k, kFaces[f].top, p, 0.0) * scale < -g.radius;
                }
                if (!out) faces |= 1u << f;
            }
            if (!faces) continue;
            for (int id : g.points) {
                const Vec3 d = points[id] - c;
                double* x = &s.local[3 * std::size_t(id)];
                x[0] = glm::dot(d, u);
                x[1] = glm::dot(d, v);
                x[2] = glm::dot(d, nz);
                unsigned code = 0;
                for (int f = 0; f < 5; ++f) code |= outcode(kFaces[f].top, toFace(kFaces[f], x), near) << (5 * f);
                s.codes[id] = code;
            }
            for (int j : g.elements) {
                if (std::size_t(j) == i) continue;
                const Vec3& nj = normals[j];
                const double h = glm::dot(nj, centroids[j] - c);  // < 0: j's front faces c
                if (std::abs(h) <= plane_tolerance) continue;
                const int id = h < 0.0 ? j : kHemicubeBackFace;
                const double nl[3] = {glm::dot(nj, u), glm::dot(nj, v), glm::dot(nj, nz)};
                const int begin = vertex_offset[j], end = vertex_offset[j + 1];
                const int count = end - begin;
                unsigned all_codes = ~0u, any_codes = 0u;
                for (int k = begin; k < end; ++k) {
                    all_codes &= s.codes[vertex_ids[k]];
                    any_codes |= s.codes[vertex_ids[k]];
                }
                for (int f = 0; f < 5; ++f) {
                    if (!(faces & (1u << f)) || ((all_codes >> (5 * f)) & 31u)) continue;
                    const FaceAxes& axes = kFaces[f];
                    const unsigned any = (any_codes >> (5 * f)) & 31u;
                    P3* poly = s.clip_a.data();
                    for (int k = 0; k < count; ++k)
                        poly[k] = toFace(axes, &s.local[3 * std::size_t(vertex_ids[begin + k])]);
                    int m = count;
                    P3* other = s.clip_b.data();
                    for (int plane = 0; plane < 5 && any; ++plane) {
                        if (!(any & (1u << plane))) continue;
                        int out = 0;
                        for (int k = 0; k < m; ++k) {
                            const P3& p = poly[k];
                            const P3& q = poly[k + 1 == m ? 0 : k + 1];
                            const double dp = planeValue(plane, axes.top, p, near);
                            const double dq = planeValue(plane, axes.top, q, near);
                            if (dp >= 0.0) other[out++] = p;
                            if ((dp >= 0.0) != (dq >= 0.0)) {
                                // From the inside vertex towards the outside one.
                                const P3& in = dp >= 0.0 ? p : q;
                                const P3& ex = dp >= 0.0 ? q : p;
                                const double din = dp >= 0.0 ? dp : dq, dex = dp >= 0.0 ? dq : dp;
                                const double t = din / (din - dex);
                                other[out++] = {in.a + t * (ex.a - in.a), in.b + t * (ex.b - in.b),
                                                in.w + t * (ex.w - in.w)};
                            }
                        }
                        std::swap(poly, other);
                        m = out;
                        if (m < 3) break;
                    }
                    if (m < 3) continue;
                    const double plane_normal_x[3] = {nl[0], nl[1], nl[2]};
                    draw(poly, m, f, id, toFace(axes, plane_normal_x), h, s);
                    ++drawn;
                }
            }
        }
        draws.fetch_add(drawn, std::memory_order_relaxed);
    }
};

// ------------------------------------------------------------------------------------------
HemicubeFormFactors::HemicubeFormFactors(int resolution) : resolution_(resolution) {
    checkResolution(resolution);
    impl_ = std::make_unique<Impl>();
    impl_->n = resolution;
}

HemicubeFormFactors::HemicubeFormFactors(const Params& params)
    : HemicubeFormFactors(int(params.integer("resolution"))) {
    exact_touching_ = params.word("touching") == "exact";
    reciprocal_emitters_ = params.boolean("reciprocal_emitters");
}

namespace {

// Per element, the elements that share a vertex position with it (positions equal to 1e-9 of
// the scene's extent), lie in another plane, and whose input polygons no third polygon can
// come between (core/occlusion.h).
constexpr double kTouchingFoldCos = 0.98480775301220802;  // cos(10 degrees)

std::vector<std::vector<int>> touchingPairs(const Mesh& mesh, const OcclusionAnalysis& occlusion) {
    Vec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
    for (const Vec3& p : mesh.points) lo = glm::min(lo, p), hi = glm::max(hi, p);
    const double cell = 1e-9 * std::max(glm::length(hi - lo), 1e-300);
    std::map<std::array<long long, 3>, std::vector<int>> at;  // quantised position -> elements
    auto key = [&](const Vec3& p) {
        return std::array<long long, 3>{std::llround((p.x - lo.x) / cell), std::llround((p.y - lo.y) / cell),
                                        std::llround((p.z - lo.z) / cell)};
    };
    for (std::size_t i = 0; i < mesh.size(); ++i)
        for (int v : mesh.elements[i].vertex_ids) at[key(mesh.points[std::size_t(v)])].push_back(int(i));
    std::vector<std::vector<int>> out(mesh.size());
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Element& a = mesh.elements[i];
        for (int v : a.vertex_ids)
            for (int j : at[key(mesh.points[std::size_t(v)])]) {
                const Element& b = mesh.elements[std::size_t(j)];
                // Itself, or a neighbour folded by less than kTouchingFold: a tessellated curved
                // surface's neighbours see each other at grazing angles (F near 0), where the
                // hemicube's proximity error is small and an exact F per pair costs the most.
                if (std::size_t(j) == i || glm::dot(a.normal, b.normal) > kTouchingFoldCos) continue;
                if (occlusion.mayBeBlocked(a.polygon, b.polygon)) continue;
                out[i].push_back(j);
            }
        std::sort(out[i].begin(), out[i].end());
        out[i].erase(std::unique(out[i].begin(), out[i].end()), out[i].end());
    }
    return out;
}

}  // namespace

// The exact F_ij replaces the hemicube's point-to-area value for each touching j (where the
// proximity assumption errs most: -5% for perpendicular unit squares sharing an edge, and the
// exact values are reciprocal); the other entries are scaled so that the row keeps the hemicube's
// covered total, the cosine-weighted solid angle the scene fills above the centroid:
//   F_ij <- F_ij (covered - sum_touching F_exact) / (covered - sum_touching F_hemicube).
void HemicubeFormFactors::takeTouchingPairsExactly(std::size_t i, std::span<double> row, double covered) const {
    const Impl& m = *impl_;
    const std::vector<int>& near = m.touching[i];
    if (near.empty()) return;
    auto polygon = [&](std::size_t k) {
        std::vector<Vec3> out;
        for (int v = m.vertex_offset[k]; v < m.vertex_offset[k + 1]; ++v) out.push_back(m.points[std::size_t(m.vertex_ids[std::size_t(v)])]);
        return out;
    };
    const std::vector<Vec3> own = polygon(i);
    double hemicube = 0.0, exact = 0.0;
    for (int j : near) {
        hemicube += row[std::size_t(j)];
        row[std::size_t(j)] = exactFormFactor(own, polygon(std::size_t(j)));
        exact += row[std::size_t(j)];
    }
    const double rest = covered - hemicube;
    const double scale = rest > 0.0 ? std::max(0.0, covered - exact) / rest : 1.0;
    std::size_t k = 0;  // near is sorted
    for (std::size_t j = 0; j < row.size(); ++j) {
        if (k < near.size() && std::size_t(near[k]) == j) {
            ++k;
            continue;
        }
        row[j] *= scale;
    }
    m.exact_touching.fetch_add(long(near.size()), std::memory_order_relaxed);
}

HemicubeFormFactors::~HemicubeFormFactors() = default;

void HemicubeFormFactors::prepare(const Mesh& mesh, const RunContext& context) {
    const int n = impl_->n;
    impl_ = std::make_unique<Impl>();
    impl_->n = n;
    impl_->prepare(mesh);
    if (exact_touching_) {
        // The pair rows of the polygons with touching elements, made on demand (the driver's
        // analysis where it has one, else this kernel's own: OcclusionUse::Nothing hands none).
        std::unique_ptr<OcclusionAnalysis> own;
        if (!context.occlusion) own = std::make_unique<OcclusionAnalysis>(mesh);
        impl_->touching = touchingPairs(mesh, context.occlusion ? *context.occlusion : *own);
    }
    prepareReciprocalEmitters(mesh);
}

void HemicubeFormFactors::computeRow(std::size_t i, std::span<double> row, const RunContext&) const {
    Impl& m = *impl_;
    auto scratch = m.acquire();
    m.rasterise(i, *scratch);
    double back = 0.0, covered = 0.0;
    m.accumulate(*scratch, row, back, covered);
    m.release(std::move(scratch));
    if (exact_touching_) takeTouchingPairsExactly(i, row, covered);
    applyReciprocalEmitters(i, row);
    m.rows.fetch_add(1, std::memory_order_relaxed);
    m.back_face_fraction.fetch_add(back, std::memory_order_relaxed);
    m.covered_fraction.fetch_add(covered, std::memory_order_relaxed);
}

HemicubeView HemicubeFormFactors::render(std::size_t i) const {
    Impl& m = *impl_;
    HemicubeView view;
    view.origin = m.centroids.at(i);
    view.normal = m.normals[i];
    Impl::frame(view.normal, view.u, view.v);
    auto scratch = m.acquire();
    m.rasterise(i, *scratch);
    for (int f = 0; f < 5; ++f) {
        HemicubeFace& face = view.faces[f];
        face.width = m.faceWidth(f);
        face.height = m.faceHeight(f);
        face.element = scratch->item[f];
        face.delta_form_factor = m.table->face[f];
    }
    m.release(std::move(scratch));
    return view;
}

nlohmann::json HemicubeFormFactors::statistics() const {
    const Impl& m = *impl_;
    const long rows = m.rows.load();  // rows computed (render() calls not counted)
    nlohmann::json out = nlohmann::json::object();
    out["resolution"] = resolution_;
    out["rows_rendered"] = rows;
    if (rows > 0) {
        out["polygons_drawn_per_row"] = double(m.draws.load()) / double(rows);
        out["mean_row_sum"] = m.covered_fraction.load() / double(rows);
        out["mean_back_face_fraction"] = m.back_face_fraction.load() / double(rows);
        if (exact_touching_) out["exact_touching_pairs"] = m.exact_touching.load();
    }
    return out;
}

// ------------------------------------------------------------------------------------------
// Reciprocal emitter columns. A light is small: seen from a receiver's hemicube it covers few
// pixels (at grazing angles fewer), so the gathered F_ij of the direct light aliases, while the
// light's own hemicube sees the receiver with its own pixels and every light element with a
// hemicube of its own. With reciprocal_emitters, F_ij for an emitting element j is taken from
// j's row by reciprocity, F_ij = A_j F_ji / A_i (Cohen & Wallace eq. 2.5), which is the value a
// shooting solver uses when the light shoots. Per pair, the row that sees the pair with more
// pixels is used: j's when A_j |n_j . d| < A_i |n_i . d| (d between the centroids), so a receiver
// much smaller than a light element (an adaptive mesh's) keeps its own row, where the light is
// the larger image. Only for small lights (emitting area at most kSmallLightsFraction of the
// scene's): emitter rows are computed once in prepare() (dense, in parallel), and skipped when
// they would take more than kEmitterRowBytes. A row i then sums to 1 only up to the
// reciprocity error of its emitter columns (Southwell's light shots have the same). The emitters
// are those of the mesh prepare() was given: a live emission edit (Driver::editSurface) keeps
// the rows, so making a wall glow there gives other form factors than a cold solve of the edited
// scene would (reciprocal_emitters=false: F depends on the geometry alone).
namespace {
constexpr double kEmitterRowBytes = 256.0 * 1024.0 * 1024.0;
constexpr double kSmallLightsFraction = 0.1;  // emitting area / total area, at most
}

void HemicubeFormFactors::prepareReciprocalEmitters(const Mesh& mesh) {
    Impl& m = *impl_;
    m.emitters.clear();
    m.emitter_rows.clear();
    m.areas.clear();
    if (!reciprocal_emitters_) return;
    double total_area = 0.0, emitting_area = 0.0;
    for (std::size_t j = 0; j < mesh.size(); ++j) {
        const Element& element = mesh.elements[j];
        total_area += std::max(element.area, 0.0);
        if (std::max({element.emission.r, element.emission.g, element.emission.b}) > 0.0 && element.area > 0.0) {
            m.emitters.push_back(j);
            emitting_area += element.area;
        }
    }
    // Only small lights: where emitters cover much of the scene (a furnace, whose every element
    // emits) they are seen with as many pixels as anything else, and swapping their columns
    // would only break the rows' sum to 1 that makes gathering exact there.
    if (emitting_area > kSmallLightsFraction * total_area ||
        double(m.emitters.size()) * double(mesh.size()) * sizeof(double) > kEmitterRowBytes) {
        m.emitters.clear();
        return;
    }
    for (const Element& e : mesh.elements) m.areas.push_back(e.area);
    m.emitter_rows.assign(m.emitters.size(), std::vector<double>(mesh.size(), 0.0));
    tbb::parallel_for(std::size_t(0), m.emitters.size(), [&](std::size_t k) {
        auto scratch = m.acquire();
        m.rasterise(m.emitters[k], *scratch);
        double back = 0.0, covered = 0.0;
        m.accumulate(*scratch, m.emitter_rows[k], back, covered);
        m.release(std::move(scratch));
    });
}

void HemicubeFormFactors::applyReciprocalEmitters(std::size_t i, std::span<double> row) const {
    const Impl& m = *impl_;
    if (m.emitters.empty() || !(m.areas[i] > 0.0)) return;
    for (std::size_t k = 0; k < m.emitters.size(); ++k) {
        const std::size_t j = m.emitters[k];
        if (j == i) continue;
        // The side that sees the pair with more pixels: j's row when j's area projected towards i
        // is the smaller (a receiver smaller than the light keeps its own row).
        const Vec3 d = m.centroids[j] - m.centroids[i];
        if (m.areas[j] * std::abs(glm::dot(m.normals[j], d)) >= m.areas[i] * std::abs(glm::dot(m.normals[i], d))) continue;
        row[j] = m.areas[j] * m.emitter_rows[k][i] / m.areas[i];  // F_ij = A_j F_ji / A_i
    }
}

HemicubeView renderHemicube(const Mesh& mesh, std::size_t i, int resolution) {
    HemicubeFormFactors kernel(resolution);
    kernel.prepare(mesh, RunContext{});
    return kernel.render(i);
}

}  // namespace rad

RAD_REGISTER_FORM_FACTORS(rad::HemicubeFormFactors, "hemicube",
                          "hemicube z-buffer rasteriser at each centroid (occlusion, Cohen & Greenberg 1985)",
                          std::vector<rad::ParamSpec>{
                              rad::ParamSpec::integer("resolution", 128, 8, 4096,
                                                      "pixels across the top face (even); side faces are N x N/2"),
                              rad::ParamSpec::word("touching", "exact", {"hemicube", "exact"},
                                                   "exact: elements sharing a vertex that nothing can come between take the exact "
                                                   "F, the rest of the row scaled to the hemicube's covered total (reciprocal "
                                                   "where the proximity error is largest: shooting holds the furnace per element)"),
                              rad::ParamSpec::boolean("reciprocal_emitters", true,
                                                      "F_ij to an emitting element j from j's own row: A_j F_ji / A_i")})
