// discontinuity: meshes that follow the shadows. Radiosity B(x) on a receiver is smooth except
// along curves where the view of the emitters changes; an element that straddles such a curve
// averages two different regimes (lit and shadowed floor around a block's foot) and no amount
// of refinement elsewhere fixes it. This mesher finds those curves for polygonal emitters and
// cuts the receivers along them before meshing (lecture, section 4):
//   D0  contact boundaries: where an occluder touches the receiver (an edge of another polygon
//       in the receiver's plane: the Cornell blocks' footprints); B itself jumps there.
//   D1  umbra and penumbra boundaries, from EV events (an emitter vertex and a silhouette edge
//       of an occluder) and VE events (an occluder vertex and an emitter edge): the edge
//       projected through the vertex onto the receiver (similar triangles). Across them the
//       derivative of B jumps.
//   D2  the same events inside the penumbra, where the second derivative jumps.
// (meshers/shadow_boundaries.h computes the segments: conservative, an event hidden behind
// another occluder is kept too.) Two ways to cut, parameter `order`
// (meshers/polygon_split.h: a convex polygon that a segment crosses is cut by the segment's line,
// recursively, one segment after the other):
//   grid_then_cut (default): the polygon's uniform grid (meshers/uniform.cpp: a quad's nu x nv
//       bilinear grid, any other polygon's fan of barycentric grids, no edge longer than
//       max_edge), then each cell that segments cross is cut along them. The grid stays
//       conforming wherever a boundary runs on through the neighbouring cell.
//   cut_then_grid: the polygon is cut into pieces along the segments first, each piece then
//       meshed with the uniform rule. The pieces do not conform to each other (T-vertices along
//       the cuts), and thin pieces get whole grids of thin elements: on the Cornell box at
//       max_edge 0.05 it makes 3,280 elements where grid_then_cut makes 1,955 (uniform: 1,287),
//       with a mean Gouraud probe error, T-vertices not anchored, of 2.9% against 3.2% at 1,955
//       (uniform 3.8% at 1,934); anchored, see below.
// Either way no element straddles a boundary. Across a D0 boundary elements share no points
// (B jumps there: Gouraud display must not average the lit floor with the dark floor under a
// block; on the Cornell box this alone took the mean probe error from 3.44% to 2.94%). The
// segments are kept in Mesh::boundaries for display. Where a cut cell's corner lies inside an
// uncut neighbour's edge (a T-vertex) it is anchored to that edge (Mesh::anchors), so Gouraud
// display has no crack there (anchorTVertices; `anchor_t_vertices`, default true). No crack has a
// price where the two sides' corners interleave along one line (cut_then_grid's pieces along a
// cut): a display without cracks must then be linear over the whole run of the line. On the
// Cornell box at max_edge 0.05 (hemicube, Southwell) the mean Gouraud probe error goes from 3.17%
// to 3.33% (grid_then_cut, 158 anchors) and from 2.94% to 4.61% (cut_then_grid, 683 anchors);
// inserting the T-vertices into the neighbours' polygons instead would keep both. Elements are ordered by input polygon,
// then cell by cell (grid_then_cut) or piece by piece (cut_then_grid).
//
// Parameters: max_edge (as uniform); contact, vertex_edge, edge_vertex (which events to use);
// max_segments (per receiver polygon: the first that many, D0 first then the longest, cut it);
// order; anchor_t_vertices. predictElements() computes the boundaries (independent of max_edge, cheap next to the
// form factors) and counts the elements exactly (see predictElements for the one exception).
//
// References: P. Heckbert, "Discontinuity meshing for radiosity", Third Eurographics Workshop
// on Rendering, 1992; D. Lischinski, F. Tampieri, D. P. Greenberg, "Discontinuity meshing for
// accurate radiosity", IEEE Computer Graphics and Applications 12(6), 1992.
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "core/geometry.h"
#include "meshers/mesh_builder.h"
#include "meshers/polygon_split.h"
#include "meshers/shadow_boundaries.h"

namespace rad {

class DiscontinuityMeshing final : public Mesher {
public:
    explicit DiscontinuityMeshing(const Params& params)
        : max_edge_(params.real("max_edge")), max_segments_(std::size_t(params.integer("max_segments"))),
          grid_first_(params.word("order") == "grid_then_cut"), anchor_(params.boolean("anchor_t_vertices")) {
        options_.contact = params.boolean("contact");
        options_.vertex_edge = params.boolean("vertex_edge");
        options_.edge_vertex = params.boolean("edge_vertex");
    }

    Mesh build(const Scene& scene, const RunContext& context) override {
        const Cuts cuts = cut(scene, context);
        MeshBuilder builder(scene);
        for (std::size_t p = 0; p < scene.polygons.size(); ++p) {
            for (const auto& element : elementsOf(scene, cuts, p)) {
                std::vector<int> ids;
                for (const Vec3& v : element) ids.push_back(builder.point(int(p), v));
                builder.element(ids, int(p));
            }
            context.throwIfCancelled();
            context.report("mesh", 0.5 + 0.5 * double(p + 1) / double(scene.polygons.size()));
        }
        Mesh mesh = builder.finish();
        for (const auto& lines : cuts.lines) mesh.boundaries.insert(mesh.boundaries.end(), lines.begin(), lines.end());
        separateAtContacts(mesh, cuts.contact, 10.0 * boundaryTolerance(scene, options_));
        if (anchor_) anchorTVertices(mesh, cuts.contact, 10.0 * boundaryTolerance(scene, options_));
        return mesh;
    }

    // cut_then_grid: the uniform rule's count on each piece, quads nu x nv, other pieces (k - 2) n^2
    // (exact). grid_then_cut: the cut cells counted one by one while there are at most 2 million
    // cells; above that the uncut cells alone (a lower bound, already far beyond any memory).
    double predictElements(const Scene& scene) const override {
        const Cuts cuts = cut(scene, RunContext{});
        double total = 0.0;
        for (std::size_t p = 0; p < scene.polygons.size(); ++p) {
            if (grid_first_) {
                const double cells = cellCount(scene.polygons[p].vertices);
                total += cells > 2e6 ? cells : double(elementsOf(scene, cuts, p).size());
                continue;
            }
            for (const auto& piece : cuts.pieces[p]) total += cellCount(piece);
        }
        return total;
    }

private:
    struct Cuts {
        std::vector<std::vector<std::array<Vec3, 2>>> lines;    // the segments used, per input polygon
        std::vector<std::vector<std::array<Vec3, 2>>> contact;  // the D0 segments among them
        std::vector<std::vector<std::vector<Vec3>>> pieces;     // cut_then_grid: the polygon's pieces
        double tolerance = 0.0;
    };

    Cuts cut(const Scene& scene, const RunContext& context) const {
        const auto segments = shadowBoundaries(scene, options_, context);
        Cuts out;
        out.tolerance = boundaryTolerance(scene, options_);
        out.lines.resize(scene.polygons.size());
        out.contact.resize(scene.polygons.size());
        out.pieces.resize(scene.polygons.size());
        for (std::size_t p = 0; p < scene.polygons.size(); ++p) {
            // D0 first (shadowBoundaries lists them first), then the longest events.
            std::vector<BoundarySegment> used = segments[p];
            std::stable_sort(used.begin(), used.end(), [](const BoundarySegment& a, const BoundarySegment& b) {
                const bool a0 = a.kind == BoundaryKind::Contact, b0 = b.kind == BoundaryKind::Contact;
                if (a0 != b0) return a0;
                return glm::length(a.b - a.a) > glm::length(b.b - b.a);
            });
            if (used.size() > max_segments_) used.resize(max_segments_);
            for (const BoundarySegment& s : used) {
                out.lines[p].push_back({s.a, s.b});
                if (s.kind == BoundaryKind::Contact) out.contact[p].push_back({s.a, s.b});
            }
            const auto& polygon = scene.polygons[p].vertices;
            if (!grid_first_) out.pieces[p] = splitAlongSegments(polygon, polygonUnitNormal(polygon), out.lines[p], out.tolerance);
        }
        return out;
    }

    // The elements of input polygon p, as corner positions.
    std::vector<std::vector<Vec3>> elementsOf(const Scene& scene, const Cuts& cuts, std::size_t p) const {
        std::vector<std::vector<Vec3>> out;
        if (!grid_first_) {
            for (const auto& piece : cuts.pieces[p]) {
                auto cells = uniformCells(piece);
                out.insert(out.end(), cells.begin(), cells.end());
            }
            return out;
        }
        const auto& polygon = scene.polygons[p].vertices;
        const Vec3 normal = polygonUnitNormal(polygon);
        for (const auto& cell : uniformCells(polygon)) {
            // Only the segments whose bounding box meets the cell's can cut it.
            Vec3 lo(INFINITY), hi(-INFINITY);
            for (const Vec3& v : cell) { lo = glm::min(lo, v); hi = glm::max(hi, v); }
            std::vector<std::array<Vec3, 2>> near;
            for (const auto& s : cuts.lines[p])
                if (glm::all(glm::lessThanEqual(glm::min(s[0], s[1]), hi + cuts.tolerance)) &&
                    glm::all(glm::greaterThanEqual(glm::max(s[0], s[1]), lo - cuts.tolerance)))
                    near.push_back(s);
            if (near.empty()) {
                out.push_back(cell);
                continue;
            }
            auto pieces = splitAlongSegments(cell, normal, near, cuts.tolerance);
            out.insert(out.end(), pieces.begin(), pieces.end());
        }
        return out;
    }

    // The uniform rule's element count on a polygon, without making them.
    double cellCount(const std::vector<Vec3>& v) const {
        if (v.size() == 4) return double(quadDivisions(v, 0)) * double(quadDivisions(v, 1));
        const double n = fanDivisions(v);
        return double(v.size() - 2) * n * n;
    }

    // B itself jumps across a D0 boundary (lit floor outside a block's foot, dark floor under it),
    // so the display must not average across one: a point on D0 segments is shared only by the
    // elements of one sector between the D0 rays leaving it; every other sector gets its own copy.
    static void separateAtContacts(Mesh& mesh, const std::vector<std::vector<std::array<Vec3, 2>>>& contact, double tolerance) {
        std::vector<std::vector<std::size_t>> incident(mesh.points.size());
        for (std::size_t i = 0; i < mesh.size(); ++i)
            for (int v : mesh.elements[i].vertex_ids) incident[std::size_t(v)].push_back(i);
        const std::size_t original = mesh.points.size();
        for (std::size_t p = 0; p < original; ++p) {
            if (incident[p].empty()) continue;
            const Vec3 P = mesh.points[p];
            std::vector<Vec3> rays;  // directions of the D0 segments leaving P
            std::vector<int> polygons;
            for (std::size_t i : incident[p]) polygons.push_back(mesh.elements[i].polygon);
            std::sort(polygons.begin(), polygons.end());
            polygons.erase(std::unique(polygons.begin(), polygons.end()), polygons.end());
            for (int polygon : polygons)
                for (const auto& [a, b] : contact[std::size_t(polygon)]) {
                    const double t = std::clamp(glm::dot(P - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
                    if (glm::length(a + t * (b - a) - P) > tolerance) continue;
                    if (glm::length(a - P) > tolerance) rays.push_back(glm::normalize(a - P));
                    if (glm::length(b - P) > tolerance) rays.push_back(glm::normalize(b - P));
                }
            if (rays.size() < 2) continue;
            const Vec3 normal = mesh.elements[incident[p][0]].normal;
            const Vec3 u = rays[0], w = glm::cross(normal, u);
            auto angle = [&](const Vec3& d) {  // around P, in [0, 2 pi), from the first ray
                const double a = std::atan2(glm::dot(d, w), glm::dot(d, u));
                return a < 0.0 ? a + 2.0 * 3.14159265358979323846 : a;
            };
            std::vector<double> cuts;
            for (const Vec3& r : rays) cuts.push_back(r == rays[0] ? 0.0 : angle(r));
            std::sort(cuts.begin(), cuts.end());
            std::map<long, int> copy_of_sector;
            for (std::size_t i : incident[p]) {
                // The element's centroid lies inside its corner at P, so it names the sector.
                const long sector = long(std::upper_bound(cuts.begin(), cuts.end(), angle(mesh.elements[i].centroid - P)) - cuts.begin());
                auto found = copy_of_sector.find(sector);
                if (found == copy_of_sector.end()) {
                    const int id = copy_of_sector.empty() ? int(p) : int(mesh.points.size());
                    if (id != int(p)) mesh.points.push_back(P);
                    found = copy_of_sector.emplace(sector, id).first;
                }
                for (int& v : mesh.elements[i].vertex_ids)
                    if (v == int(p)) v = found->second;
            }
        }
    }

    // T-vertices: a cell cut along a boundary gets corners where the cut meets its edges, and its
    // uncut neighbour (or a piece cut by fewer segments) does not, so those corners lie inside the
    // neighbour's edge; cut_then_grid's pieces do not conform along the cuts at all. Every point of
    // a surface strictly inside an edge (a, b) of another element of that surface, not one of its
    // corners, is anchored to it, v = (1 - t) v_a + t v_b: to the longest such edge, and an anchor
    // placed after the anchors of its edge's ends, longest edges first among the rest (Mesh::anchors:
    // coarsest edges first). Not across a D0 boundary: an edge lying on a contact
    // segment belongs to the other side, whose points separateAtContacts kept apart.
    void anchorTVertices(Mesh& mesh, const std::vector<std::vector<std::array<Vec3, 2>>>& contact, double tolerance) const {
        struct Edge {
            int a = 0, b = 0;
            std::size_t element = 0;
        };
        auto onContact = [&](int polygon, const Vec3& a, const Vec3& b) {
            for (const std::array<Vec3, 2>& segment : contact[std::size_t(polygon)]) {
                const Vec3& p = segment[0];
                const Vec3& q = segment[1];
                auto distance = [&](const Vec3& x) {  // from x to the segment's line
                    const double t = glm::dot(x - p, q - p) / glm::dot(q - p, q - p);
                    return glm::length(p + t * (q - p) - x);
                };
                if (distance(a) <= tolerance && distance(b) <= tolerance) return true;
            }
            return false;
        };
        // A hash grid of cells about an element across, per surface: each edge in every cell its
        // box meets, each point looked up in its own cell.
        Vec3 lo(INFINITY), hi(-INFINITY);
        for (const Vec3& v : mesh.points) lo = glm::min(lo, v), hi = glm::max(hi, v);
        double longest = 0.0;
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            const std::vector<Vec3> c = mesh.polygon(i);
            for (std::size_t k = 0; k < c.size(); ++k) longest = std::max(longest, glm::length(c[(k + 1) % c.size()] - c[k]));
        }
        const double cell = std::max({longest, 1e-6 * glm::length(hi - lo), 1e-300});
        using Key = std::array<long long, 4>;  // surface, cell x, y, z
        auto key = [&](int surface, const Vec3& x) {
            const Vec3 q = glm::floor((x - lo) / cell);
            return Key{surface, (long long)q.x, (long long)q.y, (long long)q.z};
        };
        std::map<Key, std::vector<Edge>> grid;
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            const Element& e = mesh.elements[i];
            for (std::size_t k = 0; k < e.vertex_ids.size(); ++k) {
                const Edge edge{e.vertex_ids[k], e.vertex_ids[(k + 1) % e.vertex_ids.size()], i};
                const Vec3 &a = mesh.points[std::size_t(edge.a)], &b = mesh.points[std::size_t(edge.b)];
                if (onContact(e.polygon, a, b)) continue;
                const Key from = key(e.surface, glm::min(a, b) - tolerance), to = key(e.surface, glm::max(a, b) + tolerance);
                for (long long x = from[1]; x <= to[1]; ++x)
                    for (long long y = from[2]; y <= to[2]; ++y)
                        for (long long z = from[3]; z <= to[3]; ++z) grid[Key{e.surface, x, y, z}].push_back(edge);
            }
        }
        std::vector<int> surface_of(mesh.points.size(), -1);
        for (const Element& e : mesh.elements)
            for (int v : e.vertex_ids) surface_of[std::size_t(v)] = e.surface;
        std::vector<std::pair<double, Anchor>> found;  // (edge length, anchor)
        for (std::size_t id = 0; id < mesh.points.size(); ++id) {
            if (surface_of[id] < 0) continue;
            const Vec3& x = mesh.points[id];
            const auto in = grid.find(key(surface_of[id], x));
            if (in == grid.end()) continue;
            double best = 0.0;
            Anchor anchor;
            for (const Edge& edge : in->second) {
                const Element& e = mesh.elements[edge.element];
                bool corner = false;  // x is a corner of the edge's element: no T there
                for (int v : e.vertex_ids) corner = corner || glm::length(mesh.points[std::size_t(v)] - x) <= tolerance;
                if (corner) continue;
                const Vec3 &a = mesh.points[std::size_t(edge.a)], &b = mesh.points[std::size_t(edge.b)];
                const double t = glm::dot(x - a, b - a) / glm::dot(b - a, b - a);  // x = (1 - t) a + t b
                if (!(t > 1e-9 && t < 1.0 - 1e-9) || glm::length(a + t * (b - a) - x) > tolerance) continue;
                if (glm::length(b - a) > best) best = glm::length(b - a), anchor = Anchor{int(id), edge.a, edge.b, t};
            }
            if (best > 0.0) found.push_back({best, anchor});
        }
        // Two cut cells facing each other across an edge each put a corner on it, each inside the
        // other's edge (u - Q1 - Q2 - v): anchored to each other they would form a cycle. So an
        // edge's end that is itself a T-vertex on the same line is replaced by the far end of its
        // own edge, until the ends are free (or T-vertices of another line): both then hang on (u, v).
        const std::vector<std::pair<double, Anchor>> first = found;
        std::vector<int> first_of(mesh.points.size(), -1);
        for (std::size_t k = 0; k < first.size(); ++k) first_of[std::size_t(first[k].second.point)] = int(k);
        for (auto& [length, anchor] : found) {
            const Vec3& x = mesh.points[std::size_t(anchor.point)];
            for (int* end : {&anchor.a, &anchor.b})
                for (int step = 0; step < 64; ++step) {
                    const int j = first_of[std::size_t(*end)];
                    if (j < 0) break;
                    const Anchor& host = first[std::size_t(j)].second;
                    const Vec3 &e = mesh.points[std::size_t(*end)], &c = mesh.points[std::size_t(host.a)],
                               &d = mesh.points[std::size_t(host.b)];
                    const double t = glm::dot(x - c, d - c) / glm::dot(d - c, d - c);
                    if (glm::length(c + t * (d - c) - x) > tolerance) break;  // another line
                    const int beyond = glm::dot(c - e, e - x) > 0.0 ? host.a : host.b;  // past the end, away from x
                    if (beyond == anchor.point) break;
                    *end = beyond;
                }
            const Vec3 &a = mesh.points[std::size_t(anchor.a)], &b = mesh.points[std::size_t(anchor.b)];
            anchor.t = glm::dot(x - a, b - a) / glm::dot(b - a, b - a);
            length = glm::length(b - a);
        }
        // An anchor after those of its edge's ends: by depth (0 for a point on an edge between two
        // free points, 1 + the deeper end's otherwise), then longest edge first. A cycle (collinear
        // edges overlapping from both sides, as cut_then_grid's pieces can) is broken by dropping the
        // anchor that closes it.
        std::vector<int> anchor_of(mesh.points.size(), -1), depth;
        for (std::size_t k = 0; k < found.size(); ++k) anchor_of[std::size_t(found[k].second.point)] = int(k);
        std::vector<bool> dropped(found.size(), false);
        for (bool again = true; again;) {
            again = false;
            depth.assign(found.size(), -1);  // -1: not yet, -2: on the stack
            std::function<int(std::size_t)> depthOf = [&](std::size_t k) -> int {
                if (depth[k] >= 0 || depth[k] == -2) return depth[k];
                depth[k] = -2;
                int d = 0;
                for (int end : {found[k].second.a, found[k].second.b}) {
                    const int j = anchor_of[std::size_t(end)];
                    if (j < 0 || dropped[std::size_t(j)]) continue;
                    const int e = depthOf(std::size_t(j));
                    if (e == -2 || again) {  // k closes a cycle: drop its anchor and start again
                        if (!again) dropped[k] = true;
                        again = true;
                        return -2;
                    }
                    d = std::max(d, e + 1);
                }
                return depth[k] = d;
            };
            for (std::size_t k = 0; k < found.size() && !again; ++k)
                if (!dropped[k]) depthOf(k);
        }
        std::vector<std::size_t> order;
        for (std::size_t k = 0; k < found.size(); ++k)
            if (!dropped[k]) order.push_back(k);
        std::stable_sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) {
            return depth[p] != depth[q] ? depth[p] < depth[q] : found[p].first > found[q].first;
        });
        for (std::size_t k : order) mesh.anchors.push_back(found[k].second);
    }

    int divisions(double length) const { return int(std::max(1.0, std::ceil(length / max_edge_ - 1e-9))); }

    // nu (axis 0: edges 0 and 2) or nv (axis 1: edges 1 and 3) of a quad, as uniform.cpp.
    int quadDivisions(const std::vector<Vec3>& v, int axis) const {
        return axis == 0 ? divisions(std::max(glm::length(v[1] - v[0]), glm::length(v[2] - v[3])))
                         : divisions(std::max(glm::length(v[3] - v[0]), glm::length(v[2] - v[1])));
    }

    // One n for the whole fan (its inner edges conform): the longest edge or diagonal from vertex 0.
    int fanDivisions(const std::vector<Vec3>& v) const {
        double longest = 0.0;
        for (std::size_t k = 0; k < v.size(); ++k) longest = std::max(longest, glm::length(v[(k + 1) % v.size()] - v[k]));
        for (std::size_t k = 2; k < v.size(); ++k) longest = std::max(longest, glm::length(v[k] - v[0]));
        return divisions(longest);
    }

    // The uniform rule (meshers/uniform.cpp) on one convex polygon: a quad's nu x nv bilinear grid,
    // row by row; any other polygon's fan of barycentric grids, one n for the whole fan.
    std::vector<std::vector<Vec3>> uniformCells(const std::vector<Vec3>& v) const {
        std::vector<std::vector<Vec3>> out;
        if (v.size() == 4) {
            const int nu = quadDivisions(v, 0), nv = quadDivisions(v, 1);
            auto at = [&](int iu, int iv) {  // bilinear P(u, v)
                const double u = double(iu) / nu, w = double(iv) / nv;
                return (1 - u) * (1 - w) * v[0] + u * (1 - w) * v[1] + u * w * v[2] + (1 - u) * w * v[3];
            };
            for (int iv = 0; iv < nv; ++iv)
                for (int iu = 0; iu < nu; ++iu) out.push_back({at(iu, iv), at(iu + 1, iv), at(iu + 1, iv + 1), at(iu, iv + 1)});
            return out;
        }
        const int n = fanDivisions(v);
        for (std::size_t k = 1; k + 1 < v.size(); ++k) {
            // Barycentric grid of triangle (A, B, C): point (a, b) = A + (B - A) a / n + (C - A) b / n.
            const Vec3 &A = v[0], &B = v[k], &C = v[k + 1];
            auto at = [&](int a, int b) { return A + (B - A) * (double(a) / n) + (C - A) * (double(b) / n); };
            for (int b = 0; b < n; ++b)
                for (int a = 0; a + b < n; ++a) {
                    out.push_back({at(a, b), at(a + 1, b), at(a, b + 1)});                               // upright
                    if (a + b + 1 < n) out.push_back({at(a + 1, b), at(a + 1, b + 1), at(a, b + 1)});  // inverted
                }
        }
        return out;
    }

    double max_edge_;
    std::size_t max_segments_;
    bool grid_first_;
    bool anchor_;
    ShadowBoundaryOptions options_;
};

}  // namespace rad

RAD_REGISTER_MESHER(rad::DiscontinuityMeshing, "discontinuity",
                    "shadow boundaries (D0 contact, EV / VE events) cut the polygons, pieces meshed as uniform",
                    {rad::ParamSpec::real("max_edge", 0.1, 1e-9, 1e12, "longest element edge, scene units"),
                     rad::ParamSpec::boolean("contact", true, "D0: cut along occluder edges lying on a receiver"),
                     rad::ParamSpec::boolean("vertex_edge", true, "EV events: emitter vertex x occluder silhouette edge"),
                     rad::ParamSpec::boolean("edge_vertex", true, "VE events: occluder vertex x emitter edge"),
                     rad::ParamSpec::integer("max_segments", 512, 0, 1000000, "most boundary segments cutting one polygon"),
                     rad::ParamSpec::word("order", "grid_then_cut", {"grid_then_cut", "cut_then_grid"},
                                          "cut the polygon then grid each piece, or grid the polygon then cut the cells"),
                     rad::ParamSpec::boolean("anchor_t_vertices", true,
                                             "anchor T-vertices to the edges they lie on (Gouraud display without cracks)")})
