// adaptive: a mesh that follows the light (lecture, section 4; Cohen & Wallace, "Radiosity and
// Realistic Image Synthesis", ch. 8, adaptive subdivision; Cohen, Greenberg, Immel & Brock 1986).
//
// build():  the uniform grid of `max_edge` (meshers/uniform.cpp), a coarse start; max_edge = 0
//           (the default) takes the uniform mesher's edge for at most `elements` elements (1,000),
//           so that the scene's smallest faces start with a few elements across: on a face meshed
//           by one element (a 0.2 m start on the Cornell box's 0.165 m blocks) the corners
//           average the element itself and the estimate below is blind (tall_block/-z stayed 13%
//           off however low the threshold).
// refine(): after each converged solve, the error estimate of every element i of surface S,
//               e_i = max_c |B_ic - Bv_ic| / L_S,
//           where Bv_i is the mean of the Gouraud (vertex-averaged) values at i's corners, the
//           interpolant the display shows, and L_S = max_c of S's area-mean radiosity (the
//           surface's level, as in the error measure: accuracy/error_measure.h). Where B varies
//           linearly the corners average to B_i and e_i is ~0; across a shadow boundary the
//           neighbours pull the corners away and e_i is large. The elements with e_i above
//           `threshold` are split in four (quads at their edge midpoints and centre, triangles
//           at their edge midpoints), largest estimate first, while their edges stay at least
//           `min_edge` long and the mesh within `max_elements`; at most `refinements` rounds.
//           With `contact` (default), an element that a contact line runs through (D0: an edge
//           of another polygon lying in its polygon, a block's footprint on the floor;
//           meshers/shadow_boundaries.h) is split too whatever its estimate: half under a block,
//           it is lit or dark as its centroid falls, and its corners cannot show that.
//           The driver then computes the new rows and solves again from the parents' values.
//
// T-vertices: a split element's edge midpoint lies on its unsplit neighbour's edge. It is kept
// as an Anchor (core/types.h): the display gives it the value interpolated along the
// neighbour's edge, so Gouraud display has no crack; the neighbour stays one element.
// Point ids are stable: a refinement appends points and replaces each split element by its
// children in place, so elements stay ordered by input polygon. Each child's `parent` is the
// element it was cut from; an element left whole has itself as parent.
//
// Parameters: max_edge (start; 0: from elements), elements, min_edge, threshold, max_elements,
// refinements, contact.
//
// What the defaults give (Cornell box, block faces apart, hemicube 128, against its reference;
// `bench_methods --short --scenes cornell_box`): 3,182 elements, Gauss-Seidel / Jacobi / direct
// worst face 3.0% (short_block/-z), mean face error 0.44%, 6 s (direct 17 s); Southwell 4.1%,
// mean 1.6%; stochastic_jacobi 3.7%, 0.40%. (The old start, max_edge 0.2 without contact lines:
// 8.2% and 1.6% gathering, 284% shooting.) The furnace: gathering exact per element.
#include <algorithm>
#include <cmath>
#include <map>

#include "core/driver.h"
#include "core/geometry.h"
#include "io/output.h"
#include "meshers/shadow_boundaries.h"

namespace rad {

class AdaptiveMeshing final : public Mesher {
public:
    explicit AdaptiveMeshing(const Params& params)
        : max_edge_(params.real("max_edge")),
          start_elements_(params.integer("elements")),
          min_edge_(params.real("min_edge")),
          threshold_(params.real("threshold")),
          max_elements_(std::size_t(params.integer("max_elements"))),
          refinements_(int(params.integer("refinements"))),
          contact_(params.boolean("contact")) {}

    Mesh build(const Scene& scene, const RunContext& context) override {
        midpoints_.clear();
        rounds_ = 0;
        contacts_.clear();
        if (contact_) {
            ShadowBoundaryOptions options;
            options.vertex_edge = options.edge_vertex = false;  // D0 only
            for (const auto& segments : shadowBoundaries(scene, options, context)) {
                contacts_.emplace_back();
                for (const BoundarySegment& segment : segments) contacts_.back().push_back({segment.a, segment.b});
            }
        }
        return uniform()->build(scene, context);
    }

    double predictElements(const Scene& scene) const override {
        return std::min(uniform()->predictElements(scene), std::max(double(max_elements_), 0.0) + 3.0);
    }

    std::vector<double> errorEstimate(const Mesh& mesh, const std::vector<Rgb>& radiosity) const override {
        const std::vector<Rgb> at_vertices = vertexAveraged(mesh, radiosity);  // Bv, anchored
        // L_S: each surface's level, max_c of its area-mean radiosity.
        std::vector<Rgb> sum(mesh.surfaces.size(), Rgb(0.0));
        std::vector<double> area(mesh.surfaces.size(), 0.0);
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            sum[std::size_t(mesh.elements[i].surface)] += mesh.elements[i].area * radiosity[i];
            area[std::size_t(mesh.elements[i].surface)] += mesh.elements[i].area;
        }
        std::vector<double> estimate(mesh.size(), 0.0);
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            const Element& e = mesh.elements[i];
            const std::size_t s = std::size_t(e.surface);
            const Rgb level = area[s] > 0.0 ? sum[s] / area[s] : Rgb(0.0);
            const double scale = std::max({level.r, level.g, level.b});
            if (!(scale > 0.0)) continue;
            Rgb corners(0.0);
            for (int v : e.vertex_ids) corners += at_vertices[std::size_t(v)];
            corners /= double(e.vertex_ids.size());
            const Rgb difference = glm::abs(radiosity[i] - corners);  // |B_i - Bv_i|
            estimate[i] = std::max({difference.r, difference.g, difference.b}) / scale;  // e_i
        }
        return estimate;
    }

    std::optional<Mesh> refine(const Mesh& mesh, const std::vector<Rgb>& radiosity, const RunContext& context) override {
        if (rounds_ >= refinements_ || radiosity.size() != mesh.size()) return std::nullopt;
        const std::vector<double> estimate = errorEstimate(mesh, radiosity);
        // Candidates above the threshold whose children keep edges of at least min_edge, worst first.
        // Elements above the threshold, and those a contact line (D0) crosses whatever their
        // estimate (D0 is where the estimate is blind: an element half under a block is lit or
        // dark as its centroid falls), largest estimate first.
        std::vector<std::pair<double, std::size_t>> candidates;
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            const auto& ids = mesh.elements[i].vertex_ids;
            if (ids.size() != 3 && ids.size() != 4) continue;
            const bool contact = crossedByContact(mesh, i);
            if (!contact && estimate[i] <= threshold_) continue;
            if (0.5 * shortestEdge(mesh, i) < min_edge_) continue;
            candidates.emplace_back(estimate[i], i);
        }
        std::sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) {
            return a.first != b.first ? a.first > b.first : a.second < b.second;  // deterministic order
        });
        std::vector<char> split(mesh.size(), 0);
        std::size_t elements = mesh.size(), chosen = 0;
        for (const auto& [value, i] : candidates) {
            if (elements + 3 > max_elements_) break;
            split[i] = 1;
            elements += 3;
            ++chosen;
        }
        if (chosen == 0) return std::nullopt;
        ++rounds_;

        Mesh finer;
        finer.surfaces = mesh.surfaces;
        finer.polygons = mesh.polygons;
        finer.points = mesh.points;
        finer.elements.reserve(elements);
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            context.throwIfCancelled();
            const Element& e = mesh.elements[i];
            if (!split[i]) {
                Element same = e;
                same.parent = int(i);
                finer.elements.push_back(std::move(same));
                continue;
            }
            const auto& v = e.vertex_ids;
            if (v.size() == 4) {
                const int m01 = midpoint(finer, v[0], v[1]), m12 = midpoint(finer, v[1], v[2]);
                const int m23 = midpoint(finer, v[2], v[3]), m30 = midpoint(finer, v[3], v[0]);
                const int centre = int(finer.points.size());
                finer.points.push_back(0.25 * (mesh.points[std::size_t(v[0])] + mesh.points[std::size_t(v[1])] +
                                               mesh.points[std::size_t(v[2])] + mesh.points[std::size_t(v[3])]));
                for (const std::vector<int>& child : {std::vector<int>{v[0], m01, centre, m30}, {m01, v[1], m12, centre},
                                                      {centre, m12, v[2], m23}, {m30, centre, m23, v[3]}})
                    addChild(finer, e, int(i), child);
            } else {
                const int m01 = midpoint(finer, v[0], v[1]), m12 = midpoint(finer, v[1], v[2]), m20 = midpoint(finer, v[2], v[0]);
                for (const std::vector<int>& child : {std::vector<int>{v[0], m01, m20}, {m01, v[1], m12}, {m20, m12, v[2]},
                                                      {m01, m12, m20}})
                    addChild(finer, e, int(i), child);
            }
        }
        anchorTVertices(finer);
        return finer;
    }

private:
    std::unique_ptr<Mesher> uniform() const {
        const auto& entry = registry<Mesher>().get("uniform", "adaptive");
        return entry.create(Params(entry.params, {{"max_edge", ParamValue(max_edge_)},
                                                  {"elements", ParamValue(std::int64_t(start_elements_))}}));
    }

    // Does a contact segment of i's input polygon run through i's interior (not only along its
    // edges)? Cyrus-Beck clipping of the segment against i's edges, each moved inwards by a
    // margin of 1e-6 of i's size, so that a mesh that already follows the line is left alone.
    bool crossedByContact(const Mesh& mesh, std::size_t i) const {
        const Element& e = mesh.elements[i];
        if (std::size_t(e.polygon) >= contacts_.size() || contacts_[std::size_t(e.polygon)].empty()) return false;
        const auto& ids = e.vertex_ids;
        const double margin = 1e-6 * std::sqrt(std::max(e.area, 0.0));
        for (const auto& [a, b] : contacts_[std::size_t(e.polygon)]) {
            double t0 = 0.0, t1 = 1.0;
            for (std::size_t k = 0; k < ids.size() && t0 < t1; ++k) {
                const Vec3& p = mesh.points[std::size_t(ids[k])];
                const Vec3& q = mesh.points[std::size_t(ids[(k + 1) % ids.size()])];
                Vec3 inward = glm::cross(e.normal, q - p);
                const double length = glm::length(inward);
                if (!(length > 0.0)) continue;
                inward /= length;
                if (glm::dot(inward, e.centroid - p) < 0.0) inward = -inward;
                // inside: dot(inward, a + t (b - a) - p) >= margin
                const double at_a = glm::dot(inward, a - p) - margin, slope = glm::dot(inward, b - a);
                if (slope == 0.0) {
                    if (at_a < 0.0) t1 = t0;  // parallel and outside
                } else if (slope > 0.0) {
                    t0 = std::max(t0, -at_a / slope);
                } else {
                    t1 = std::min(t1, -at_a / slope);
                }
            }
            if ((t1 - t0) * glm::length(b - a) > margin) return true;
        }
        return false;
    }

    static double shortestEdge(const Mesh& mesh, std::size_t i) {
        const auto& ids = mesh.elements[i].vertex_ids;
        double shortest = INFINITY;
        for (std::size_t k = 0; k < ids.size(); ++k)
            shortest = std::min(shortest, glm::length(mesh.points[std::size_t(ids[(k + 1) % ids.size()])] -
                                                      mesh.points[std::size_t(ids[k])]));
        return shortest;
    }

    // The point halfway along edge (a, b), made once and shared by both elements of the edge.
    int midpoint(Mesh& mesh, int a, int b) {
        const auto key = std::minmax(a, b);
        auto found = midpoints_.find(key);
        if (found != midpoints_.end()) return found->second;
        const int id = int(mesh.points.size());
        mesh.points.push_back(0.5 * (mesh.points[std::size_t(a)] + mesh.points[std::size_t(b)]));
        midpoints_[key] = id;
        return id;
    }

    static void addChild(Mesh& mesh, const Element& parent, int parent_id, const std::vector<int>& ids) {
        Element child = parent;
        child.vertex_ids = ids;
        child.parent = parent_id;
        std::vector<Vec3> polygon;
        for (int v : ids) polygon.push_back(mesh.points[std::size_t(v)]);
        child.area = polygonArea(polygon);
        child.centroid = polygonCentroid(polygon);
        mesh.elements.push_back(std::move(child));
    }

    // Every edge of every element whose midpoint exists but is not the element's corner holds a
    // T-vertex: anchor it at t = 1/2 of the edge, then look for finer ones on both halves.
    // Larger elements first, so an anchor's ends are anchored (if at all) before it.
    void anchorTVertices(Mesh& mesh) const {
        std::vector<std::size_t> order(mesh.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::stable_sort(order.begin(), order.end(),
                         [&](std::size_t a, std::size_t b) { return mesh.elements[a].area > mesh.elements[b].area; });
        std::vector<char> anchored(mesh.points.size(), 0);
        for (std::size_t i : order) {
            const auto& ids = mesh.elements[i].vertex_ids;
            for (std::size_t k = 0; k < ids.size(); ++k) anchorEdge(mesh, ids, ids[k], ids[(k + 1) % ids.size()], anchored);
        }
    }

    void anchorEdge(Mesh& mesh, const std::vector<int>& corners, int a, int b, std::vector<char>& anchored) const {
        const auto found = midpoints_.find(std::minmax(a, b));
        if (found == midpoints_.end()) return;
        const int m = found->second;
        if (std::find(corners.begin(), corners.end(), m) != corners.end()) return;  // a corner, not a T-vertex
        if (!anchored[std::size_t(m)]) {
            anchored[std::size_t(m)] = 1;
            mesh.anchors.push_back({m, a, b, 0.5});  // B_m = (B_a + B_b) / 2
        }
        anchorEdge(mesh, corners, a, m, anchored);
        anchorEdge(mesh, corners, m, b, anchored);
    }

    double max_edge_;
    std::int64_t start_elements_;
    double min_edge_, threshold_;
    std::size_t max_elements_;
    int refinements_;
    bool contact_;
    int rounds_ = 0;
    std::vector<std::vector<std::pair<Vec3, Vec3>>> contacts_;  // per input polygon: its D0 segments
    std::map<std::pair<int, int>, int> midpoints_;  // edge (a < b) -> its midpoint's id
};

}  // namespace rad

RAD_REGISTER_MESHER(rad::AdaptiveMeshing, "adaptive",
                    "uniform start, then splits elements whose radiosity departs from the display's interpolant",
                    {rad::ParamSpec::real("max_edge", 0.0, 0.0, 1e12,
                                          "longest element edge of the starting uniform mesh, scene units; 0: from the scene's size and elements"),
                     rad::ParamSpec::integer("elements", 1000, 1, 1000000000,
                                             "with max_edge=0: the most elements the starting uniform mesh may have"),
                     rad::ParamSpec::real("min_edge", 0.01, 0.0, 1e12, "no split makes an edge shorter than this, scene units"),
                     rad::ParamSpec::real("threshold", 0.05, 0.0, 1e6,
                                          "split where |B_i - mean of the corner values| exceeds this fraction of the surface's level"),
                     rad::ParamSpec::integer("max_elements", 20000, 1, 100000000, "no refinement beyond this many elements"),
                     rad::ParamSpec::integer("refinements", 4, 0, 64, "rounds of refinement (each after a converged solve)"),
                     rad::ParamSpec::boolean("contact", true,
                                             "split elements crossed by a contact line (D0: a block's footprint) in every round")})
