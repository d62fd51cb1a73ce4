// hierarchical: hierarchical radiosity with BF refinement (P. Hanrahan, D. Salzman,
// L. Aupperle, "A rapid hierarchical radiosity algorithm", SIGGRAPH 1991; Cohen & Wallace,
// Radiosity and Realistic Image Synthesis, ch. 7; lecture, section 8).
//
// Every element of the mesh (with --mesher none: every input polygon) is the root of a
// quadtree: a node splits into four (a triangle into four triangles at its edge midpoints,
// a quadrilateral into four quadrilaterals through its centre, an n-gon into n quadrilaterals).
// Energy moves along LINKS between nodes at whatever levels the refinement oracle chooses:
// node p gathers from node q over the link (p <- q) with the form factor F_pq, so a far or dim
// interaction is one link between two large nodes and only bright, near ones go down to
// small nodes. At a fixed epsilon the links number O(N) for N leaves, not the N^2 entries of F.
//
//   Form factor of a link: F_pq = V_pq * F_pq^unoccluded, Lambert's exact point-to-polygon form
//     factor F_dA(x) -> q integrated over p. gather=node (default): the mean at the points
//     x_k = (c + v_k) / 2 of the part of p in front of q's plane (c its centre, v_k its vertices),
//     times that part's share of A_p. gather=leaf: a Gauss rule over p (2 x 2 points of a
//     quadrilateral's bilinear map, the degree-2 three-point rule of a triangle), or the exact double
//     integral (core/form_factor_math.h) where p straddles q's plane. On the closed furnace the
//     leaves' row sums average 1 - 5.7e-4 with the first rule, 1 - 9e-6 with the second.
//     V_pq: `visibility_rays` stratified point pairs between p and q, each weighted by the point-pair kernel cos cos / (pi r^2), V = sum of the
//     open pairs' weights / sum of all weights; V = 1 without rays where the occlusion analysis
//     shows no third surface can block the two roots' polygons.
//   BF refinement: a link is split while  max_c(rho_p,c B_q,c) F A_p > epsilon * Phi,  the power
//     it brings to p to be reflected, against Phi = sum over the roots of A max_c B_c (the power
//     leaving every surface; B = E at first). F is the link's F where the rays saw q wholly, its
//     unoccluded F where they saw it partly or not at all (a shadow's edge is where the light
//     changes). The larger of p and q is split (only nodes larger than min_area x the scene's
//     area are), and the link is replaced by links to or from its children. Hidden links are kept
//     (a later pass, with brighter sources, may refine them).
//   Variation refinement (oracle=variation): a link is split while
//     (max_c(rho_p,c B_q,c) U_pq + S_q F_pq) A_p > epsilon * Phi,  the power it may bring wrongly:
//     U_pq the uncertainty of F as one number over p (3 |Q_n - Q_1|, the embedded estimate of the
//     quadrature's error, Q_n the n-point mean above and Q_1 F at p's centre; plus the visibility's
//     uncertainty, 2 min(V, 1 - V) F_unoccluded, or F_unoccluded / rays where the rays agreed), S_q
//     max_c rho_p,c |B_child - B_q| (the source's spread, 0 while q is a leaf). Where S_q F_pq is
//     the larger part and q has children, q is split (that resolves B_q; splitting p would only
//     share the same error among p's children), else the larger end. A link the rays saw wholly
//     hidden (V = 0) is not stored. On the Cornell box (bench_hierarchical, epsilon 4e-5, 32 rays):
//     9.87 links per leaf, worst 0.88%, mean 0.456%; with U the point range of F (max - min of the
//     n values), the larger end always split and hidden links kept: 13.9, 1.31%, 0.490% (16 rays).
//   Gathering, gather=node (Hanrahan et al.):
//               g_p = rho_p * sum_{links p <- q} F_pq B_q         (every node)
//               B_leaf = E + sum of g over the leaf and its ancestors
//     Every leaf of a node gathers the node's mean F_pq: near an edge or a corner, where F_dA(x)->q
//     varies across p, a leaf's form factors sum to more or less than 1 (0.90 to 1.30 on the furnace
//     with --mesher none): per element 19.6% off at rho 0.5 (adaptive 27%), and at rho 0.99 the
//     excess leaves' feedback creates energy (B 206 to 374 instead of 100). The solve warns when a
//     leaf's form factors sum to more than 1.01.
//   Gathering, gather=leaf: each leaf p gathers through its own links and its ancestors' links at
//     its own form factor,  B_leaf = E + rho_p sum_{links a <- q, a = p or an ancestor} F_pq V_aq B_q,
//     with V_aq the link's visibility: a leaf's row is its own F to a partition of the scene, so it
//     sums to 1 in a closed scene and the furnace holds on every element (0.00% at rho 0.5, at most
//     0.04% at rho 0.99, every mesher; tests/test_hierarchical.cpp). The source stays the node
//     (B_q its leaves' area mean); the price is one F per leaf and ancestor link: on the Cornell box
//     at its defaults 2.5x the time of gather=node, worst surface
//     1.54% and mean 0.69% against gather=node's 1.42% and 0.50%, whose links partly make up for the
//     light the coarse sources lose by the energy they create.
//   Pull:       B_node = sum_children A_c B_c / A_node (its children's area mean).
//   One iteration is one sweep of gathering and push-pull: Jacobi (every node from the
//   previous sweep's B) or Gauss-Seidel (root by root, each root's tree from the B the
//   sweep has already updated). The residual is that of the hierarchical system,
//   r = K(B) - B with K one Jacobi sweep, evaluated after every step.
//   Refinement breadth first: each round splits what the oracle says in order (the nodes are
//   numbered the same on any thread count), then computes the new links' F and visibility in
//   parallel; the links kept are those of the paper's depth-first recursion.
//   Refinement interleaved with solving (as in the paper): the links are first refined
//   with B = E; whenever the residual falls below max(tolerance, 1e-3) the links are refined
//   again with the current B, until a pass splits nothing (or `max_refinements` passes).
//
// The solution is the leaves: SolverState::mesh holds them as elements (parent = the mesh
// element they were cut from), with T-vertices where a leaf meets smaller ones (Mesh::anchors).
//
// Roots: a root's hidden part (the floor under a block) drags down its mean B, which coarse links
// from it then carry: cut such parts off with `--mesher discontinuity:max_edge=1,vertex_edge=false,
// edge_vertex=false` (the blocks' contact lines only). On the Cornell box so: worst 1.3%, mean 0.47%
// (with --mesher none: 2.2%, 1.0%). With gather=node its leaves' row sums stray from 1 (above), so
// its operator's spectral radius exceeds rho: near rho = 1 the solution creates energy (warned) or
// diverges (0.999; the driver reports it); with gather=leaf it is at most rho. Links per leaf grow as 1 / epsilon (each node links to one distance shell of nodes);
// at a fixed epsilon they grow linearly with the leaves (tests/test_hierarchical.cpp).
//
// Size: the roots start with one link per pair that face each other, N^2 in the roots (no
// clustering). Before anything is built they are predicted (from a sample of receivers), and a
// mesh whose initial links exceed max_root_links, or whose links alone exceed half the physical
// memory, is refused with one line (exit 2): Lucy's box with --mesher none, 33,343 roots, would
// start with about 2.05e8 links (4.9 GB; 1.1e9 pairs evaluated, hours on 2 cores); stochastic_jacobi
// stores none. (Measured: the Cornell box's 3,409 uniform elements, 7.4e6 initial links, solve in
// 31 s on 2 cores at load 5; the teapot box's 6,325 roots start with 3.1e6.)
//
// Parameters: epsilon, min_area, visibility_rays, iteration (jacobi | gauss_seidel), oracle,
// gather (node | leaf), max_refinements, seed (0: the run's), max_root_links, tolerance, max_iterations.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <sstream>
#include <tuple>

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/driver.h"
#include "core/errors.h"
#include "core/form_factor_math.h"
#include "core/geometry.h"
#include "core/occlusion.h"
#include "core/random.h"
#include "core/services.h"
#include "formfactors/embree_scene.h"
#include "solvers/ray_shooting.h"
#include "solvers/solver_support.h"

namespace rad {

namespace {

std::vector<ParamSpec> hierarchicalParams() {
    std::vector<ParamSpec> specs = iterativeSolverParams();
    for (ParamSpec& s : specs)
        if (s.name == "tolerance") s.default_value = 1e-5;
    specs.push_back(ParamSpec::real("epsilon", 2e-5, 0.0, 1.0,
                                    "split a link while the power it brings, max(rho B) F A, exceeds epsilon x the emitted power"));
    specs.push_back(ParamSpec::real("min_area", 2e-5, 0.0, 1.0,
                                    "split only nodes larger than this fraction of the scene's surface area"));
    specs.push_back(ParamSpec::integer("visibility_rays", 16, 1, 1024,
                                       "rays per link for its visibility (only where a third surface may block)"));
    specs.push_back(ParamSpec::word("iteration", "gauss_seidel", {"jacobi", "gauss_seidel"},
                                    "one sweep over the hierarchy: jacobi (from the last sweep's B) or gauss_seidel (root by root)"));
    specs.push_back(ParamSpec::word("oracle", "bf", {"bf", "variation"},
                                    "bf: split by the power a link brings; variation: by the power it may bring wrongly "
                                    "(F's quadrature error over the receiver, visibility's uncertainty, the source's spread of B)"));
    specs.push_back(ParamSpec::word("gather", "node", {"node", "leaf"},
                                    "node: each node gathers at its own F and pushes it down to its leaves (Hanrahan et al.); "
                                    "leaf: each leaf gathers through its own and its ancestors' links at its own F (conserves "
                                    "per element: the furnace holds on every element)"));
    specs.push_back(ParamSpec::integer("max_refinements", 12, 1, 1000,
                                       "link refinement passes (the first with B = E, then after each convergence)"));
    specs.push_back(ParamSpec::integer("seed", 0, 0, std::numeric_limits<std::int64_t>::max(),
                                       "seed of the visibility rays (0: the run's seed, --seed)"));
    specs.push_back(ParamSpec::integer("max_root_links", 25'000'000, 0, std::numeric_limits<std::int64_t>::max(),
                                       "refuse a mesh whose roots start with more links than this (one per pair of roots "
                                       "that face each other: N^2, no clustering; 2.5e7 links are 0.6 GB, about 2 minutes on 2 cores "
                                       "for the Cornell box's meshes)"));
    return specs;
}

// A link of the receiver node: it gathers from `source` with F (visibility included); the
// unoccluded F is kept for the oracle, which refines partly or wholly hidden links by it
// (their shadow's edge is where the light changes).
struct Link {
    int source = 0;
    float unoccluded = 0.0f;
    // For the variation oracle: how uncertain F is as one number for the whole receiver, the
    // quadrature's estimated error (3 |Q_n - Q_1|) plus, where rays were traced, the visibility's
    // uncertainty (2 min(V, 1 - V) F_unoccluded; F_unoccluded / rays when V is 0 or 1).
    float uncertainty = 0.0f;
    double form_factor = 0.0;
};

// One term of a leaf's gathering: F from the leaf to `source` (a node at any level).
struct Gather {
    int source = 0;
    double form_factor = 0.0;
};

struct Node {
    std::vector<Vec3> polygon;
    Vec3 centroid{0.0}, normal{0.0};
    double area = 0.0;
    int root = 0;          // the mesh element it was cut from
    int parent = -1;
    int first_child = -1;  // children are consecutive nodes
    int children = 0;
    int level = 0;
    std::vector<Link> links;
};

// The children of a convex polygon: triangles and quadrilaterals into four, n-gons into n quads.
std::vector<std::vector<Vec3>> splitPolygon(const std::vector<Vec3>& p) {
    const std::size_t n = p.size();
    std::vector<Vec3> mid(n);
    for (std::size_t k = 0; k < n; ++k) mid[k] = 0.5 * (p[k] + p[(k + 1) % n]);  // mid[k] on edge (k, k+1)
    if (n == 3) return {{p[0], mid[0], mid[2]}, {mid[0], p[1], mid[1]}, {mid[2], mid[1], p[2]}, {mid[0], mid[1], mid[2]}};
    Vec3 centre(0.0);
    for (const Vec3& v : p) centre += v;
    centre /= double(n);
    std::vector<std::vector<Vec3>> out;
    for (std::size_t k = 0; k < n; ++k) out.push_back({p[k], mid[k], centre, mid[(k + n - 1) % n]});
    return out;
}

}  // namespace

class Hierarchical final : public Solver {
public:
    // Its visibility oracle reads the occlusion analysis' pair table (rows made as links ask).
    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::None, .occlusion = OcclusionUse::Pairs};
    // The variation oracle's factor on the embedded quadrature estimate |Q_n - Q_1| (measured on
    // the Cornell box: 2 to 4 give the same errors per link; 1 refines too little near corners).
    static constexpr double kQuadratureSafety = 3.0;
    // How far above 1 a leaf's gathered form factors may sum before the solve warns (visibility
    // estimated from a few rays lets a row sum stray a little).
    static constexpr double kEnergyTolerance = 0.01;

    explicit Hierarchical(const Params& params)
        : epsilon_(params.real("epsilon")), min_area_fraction_(params.real("min_area")),
          visibility_rays_(int(params.integer("visibility_rays"))), gauss_seidel_(params.word("iteration") == "gauss_seidel"),
          max_refinements_(int(params.integer("max_refinements"))), tolerance_(params.real("tolerance")),
          variation_oracle_(params.word("oracle") == "variation"), leaf_rows_(params.word("gather") == "leaf"),
          seed_parameter_(params.integer("seed")), max_root_links_(params.integer("max_root_links")) {}

    void init(RadiositySystem& system, SolverState& state) override {
        system_ = &system;
        const Mesh& mesh = system.mesh;
        if (fits_checked_ != &mesh || fits_checked_size_ != mesh.size())
            checkInitialLinks(mesh, system.run());  // before anything is built
        seed_ = stochasticSeed(system.run(), seed_parameter_);
        rays_ = &sharedRays(system, own_rays_);
        occlusion_ = system.occlusion;  // the driver's pair table (traits: OcclusionUse::Pairs); null: rays everywhere
        nodes_.clear();
        samplers_.clear();
        changed_.clear();
        rows_.clear();
        warned_ = false;
        double scene_area = 0.0;
        power_ = 0.0;
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            const Element& e = mesh.elements[i];
            Node root;
            root.polygon = mesh.polygon(i);
            root.centroid = e.centroid, root.normal = e.normal, root.area = e.area;
            root.root = int(i);
            samplers_.emplace_back(root.polygon);
            nodes_.push_back(std::move(root));
            changed_.push_back(1);
            scene_area += e.area;
        }
        min_area_ = min_area_fraction_ * scene_area;
        scene_area_ = scene_area;
        radiosity_.assign(nodes_.size(), Rgb(0.0));
        for (std::size_t i = 0; i < nodes_.size(); ++i) radiosity_[i] = mesh.elements[i].emission;  // B = E
        power_ = scenePower(mesh.elements.size());
        // Links between every pair of roots that face each other, refined with B = E: receivers
        // a block at a time (a block's pairs evaluated in parallel, then refined).
        const auto start = std::chrono::steady_clock::now();
        const std::size_t n = mesh.size();
        const std::size_t block = std::max<std::size_t>(1, (std::size_t(1) << 20) / std::max<std::size_t>(1, n));
        for (std::size_t p0 = 0; p0 < n; p0 += block) {
            system.run().throwIfCancelled();
            system.run().report("hierarchy", double(p0) / double(n));
            std::vector<std::pair<int, int>> pairs;
            for (std::size_t p = p0; p < std::min(n, p0 + block); ++p)
                for (std::size_t q = 0; q < n; ++q)
                    if (p != q) pairs.emplace_back(int(p), int(q));
            refine(evaluateLinks(pairs));
        }
        refinement_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        passes_ = 1;
        refining_ = true;
        system.run().report("hierarchy", 1.0);
        rebuildLeaves();
        pushPullAll(radiosity_);  // B of the new nodes: E pushed to the leaves, pulled up
        publish(state);
    }

    void step(RadiositySystem& system, SolverState& state) override {
        (void)system;
        if (gauss_seidel_) {
            // Root by root: gather over the root's tree from the B updated so far, then push-pull it.
            for (int r = 0; r < roots(); ++r) {
                gatherTree(r, radiosity_);
                pushPull(r, Rgb(0.0), radiosity_);
            }
        } else {
            radiosity_ = next_;  // B <- K(B), evaluated at the end of the last step
        }
        evaluate(state);
        // Converged on these links: refine them with the current B (the paper's outer loop).
        if (refining_ && passes_ < max_refinements_ && state.residual_norm <= std::max(tolerance_, 1e-3)) {
            const auto start = std::chrono::steady_clock::now();
            FlushDenormalsGuard denormals;
            power_ = scenePower(std::size_t(roots()));
            const bool changed = refinePass();
            ++passes_;
            refinement_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            refining_ = changed;
            if (changed) {
                rebuildLeaves();
                evaluate(state);
            }
        }
    }

    nlohmann::json statistics() const override {
        const LinkSums sums = linkSums();
        std::size_t links = 0, hidden = 0;
        std::vector<std::size_t> per_level;
        for (const Node& node : nodes_) {
            for (const Link& link : node.links) {
                // A link's level: the finer of its two ends.
                const std::size_t level = std::size_t(std::max(node.level, nodes_[std::size_t(link.source)].level));
                if (per_level.size() <= level) per_level.resize(level + 1, 0);
                ++per_level[level];
                hidden += link.form_factor == 0.0 ? 1 : 0;
            }
            links += node.links.size();
        }
        return {{"method", gauss_seidel_ ? "hierarchical, Gauss-Seidel sweeps" : "hierarchical, Jacobi sweeps"},
                {"roots", roots()},
                {"nodes", nodes_.size()},
                {"leaves", leaves_.size()},
                {"links", links},
                {"links_per_leaf", leaves_.empty() ? 0.0 : double(links) / double(leaves_.size())},
                {"links_per_level", per_level},
                {"hidden_links", hidden},  // stored with F = 0 (BF only: the variation oracle drops them)
                {"link_bytes", links * sizeof(Link)},
                {"node_bytes", nodes_.size() * (sizeof(Node) + sizeof(ElementSampler))},
                {"gathered_form_factor", {{"min", sums.gathered_min}, {"max", sums.gathered_max}, {"area_mean", sums.gathered_mean}}},
                {"sent_fraction_max", sums.sent_max},
                {"refinement_passes", passes_},
                {"refinement_s", refinement_s_},
                {"form_factor_evaluations", evaluations_.load()},
                {"leaf_row_entries", leaf_evaluations_.load()},
                {"visibility_rays", visibility_traced_.load()}};
    }

    std::vector<Interaction> interactions(std::size_t element) const override {
        std::vector<Interaction> out;
        if (element >= leaves_.size()) return out;
        for (int a = leaves_[element]; a >= 0; a = nodes_[std::size_t(a)].parent)  // the leaf, then its ancestors
            for (const Link& link : nodes_[std::size_t(a)].links) {
                const Node& source = nodes_[std::size_t(link.source)];
                out.push_back({source.polygon, source.level, nodes_[std::size_t(a)].level, link.form_factor});
            }
        return out;
    }

private:
    // What the links move, per leaf: S_p = sum over p and its ancestors a of sum_{links a <- q} F_aq,
    // the form factors p gathers through (1 in a closed scene, below 1 in an open one), and
    // T_l = sum over l and its ancestors s of sum_{links a <- s} A_a F_as / A_s, the fraction of
    // l's power the links deliver (at most 1: above 1, they create energy).
    struct LinkSums {
        double gathered_min = 0.0, gathered_max = 0.0, gathered_mean = 0.0, sent_max = 0.0;
    };
    LinkSums linkSums() const {
        LinkSums out;
        if (leaves_.empty()) return out;
        std::vector<double> gathered(nodes_.size(), 0.0), sent(nodes_.size(), 0.0);
        auto add = [&](std::size_t p, int source, double f) {
            gathered[p] += f;
            sent[std::size_t(source)] += nodes_[p].area * f / nodes_[std::size_t(source)].area;
        };
        for (std::size_t p = 0; p < nodes_.size(); ++p) {
            if (!leaf_rows_)
                for (const Link& link : nodes_[p].links) add(p, link.source, link.form_factor);
            for (const Gather& g : rows_[p]) add(p, g.source, g.form_factor);
        }
        // Parents come before their children: what a node gathers (gather=node), each of its leaves
        // gathers; what a source node sends, each of its leaves sends.
        for (std::size_t a = 0; a < nodes_.size(); ++a)
            if (nodes_[a].parent >= 0) {
                gathered[a] += gathered[std::size_t(nodes_[a].parent)];
                sent[a] += sent[std::size_t(nodes_[a].parent)];
            }
        out.gathered_min = INFINITY;
        double area = 0.0;
        for (int p : leaves_) {
            const double g = gathered[std::size_t(p)];
            out.gathered_min = std::min(out.gathered_min, g), out.gathered_max = std::max(out.gathered_max, g);
            out.gathered_mean += nodes_[std::size_t(p)].area * g, area += nodes_[std::size_t(p)].area;
            out.sent_max = std::max(out.sent_max, sent[std::size_t(p)]);
        }
        out.gathered_mean /= area;
        return out;
    }

    // Issue 14: the roots start with one link per pair of them that face each other (some vertex
    // of each strictly in front of the other's plane: F = 0 otherwise), N^2 in the roots, for this
    // solver has no clustering. Predicted from a deterministic sample of receivers (every k-th
    // root) against all sources; a UserError (exit 2) where they exceed max_root_links or where
    // their bytes alone exceed half the physical memory (the driver's default memory budget).
    void checkFits(const Mesh& mesh, const RunContext& context) const override {
        checkInitialLinks(mesh, context);
        fits_checked_ = &mesh, fits_checked_size_ = mesh.size();  // init() need not check it again
    }

    void checkInitialLinks(const Mesh& mesh, const RunContext& context) const {
        const std::size_t n = mesh.size();
        const double budget = 0.5 * physicalMemoryBytes();
        const double every_pair = double(n) * double(n > 0 ? n - 1 : 0);
        if (every_pair <= double(max_root_links_) && every_pair * double(sizeof(Link)) <= budget) return;
        std::vector<std::vector<Vec3>> polygons(n);
        for (std::size_t i = 0; i < n; ++i) polygons[i] = mesh.polygon(i);
        // front(a, b): some vertex of a strictly in front of b's plane.
        auto front = [&](std::size_t a, std::size_t b) {
            return anyVertexInFront(polygons[a], mesh.elements[b].centroid, mesh.elements[b].normal);
        };
        const std::size_t stride = std::max<std::size_t>(1, n / 1024);
        const std::size_t samples = (n + stride - 1) / stride;
        std::vector<std::size_t> facing(samples, 0);  // per sampled receiver, summed in order below
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, samples), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t k = r.begin(); k != r.end(); ++k) {
                context.throwIfCancelled();
                const std::size_t p = k * stride;
                for (std::size_t q = 0; q < n; ++q) facing[k] += q != p && front(p, q) && front(q, p) ? 1 : 0;
            }
        });
        double sampled = 0.0;
        for (std::size_t count : facing) sampled += double(count);
        const double links = sampled * double(n) / double(samples);  // the sample's mean per receiver, times N
        const double bytes = links * double(sizeof(Link));
        if (links <= double(max_root_links_) && bytes <= budget) return;
        std::ostringstream msg;
        msg.precision(3);
        msg << "hierarchical: the mesh's " << n << " roots start with about " << links << " links, one per pair of roots that face "
            << "each other (" << bytes / 1e9 << " GB at " << sizeof(Link) << " bytes each, before any refinement), over "
            << (links > double(max_root_links_) ? "max_root_links=" + std::to_string(max_root_links_)
                                                : "half the physical memory (" + std::to_string(long(budget / 1e9)) + " GB)")
            << ": this solver has no clustering, so its links grow as the square of the roots; use --solver stochastic_jacobi "
            << "(it stores no form factors and no links), or fewer roots (fewer input polygons, a coarser mesh)";
        throw UserError(msg.str());
    }

    int roots() const { return int(system_->mesh.size()); }
    const Rgb& reflectance(int node) const { return system_->mesh.elements[std::size_t(nodes_[std::size_t(node)].root)].reflectance; }
    const Rgb& emission(int node) const { return system_->mesh.elements[std::size_t(nodes_[std::size_t(node)].root)].emission; }
    bool splittable(int node) const { return nodes_[std::size_t(node)].area > min_area_; }
    // Phi = sum over the roots of A max_c B_c: the power leaving every surface (at first B = E,
    // the emitted power), the scale the oracle's epsilon is relative to.
    double scenePower(std::size_t roots) const {
        double phi = 0.0;
        for (std::size_t r = 0; r < roots; ++r) {
            const Rgb& b = radiosity_[r];
            phi += nodes_[r].area * std::max({b.r, b.g, b.b});
        }
        return phi;
    }

    // The link p <- q: F_pq with and without visibility (see the doc block); 0 when they cannot see each other.
    Link makeLink(int p, int q) {
        const Node& a = nodes_[std::size_t(p)];
        const Node& b = nodes_[std::size_t(q)];
        if ((evaluations_.fetch_add(1, std::memory_order_relaxed) & 1023) == 1023) system_->run().throwIfCancelled();
        const double unoccluded = unoccludedFormFactor(a, b);
        if (!(unoccluded > 0.0)) return {q, 0.0f, 0.0f, 0.0};
        // The variation oracle's uncertainty of F as one number over p: the embedded estimate
        // kQuadratureSafety |F - F_1| (F_1: F_dA->q at p's centre alone), plus F itself where p
        // straddles q's plane (a horizon across the receiver).
        double uncertainty = 0.0;
        if (variation_oracle_) {
            // Over the part of p in front of q's plane (all of p, or a share of it): the part's mean F
            // against F at the part's centre.
            double share = 1.0;
            Vec3 centre = a.centroid;
            if (!inFront(a, b)) {
                const std::vector<Vec3> part = clipToHalfSpace(a.polygon, b.centroid, b.normal);
                share = polygonArea(part) / a.area, centre = polygonCentroid(part);
            }
            const double at_centre = pointToPolygonFormFactor(centre, a.normal, b.polygon.data(), b.polygon.size(), b.normal, b.centroid);
            uncertainty = kQuadratureSafety * std::abs(unoccluded / share - at_centre) * share + (share < 1.0 ? unoccluded : 0.0);
        }
        bool traced = false;
        const double v = visibility(p, q, traced);
        if (traced) uncertainty += v > 0.0 && v < 1.0 ? 2.0 * std::min(v, 1.0 - v) * unoccluded : unoccluded / visibility_rays_;
        return {q, float(unoccluded), float(uncertainty), unoccluded * v};
    }

    // Every vertex of a on or in front of b's plane.
    static bool inFront(const Node& a, const Node& b) {
        for (const Vec3& v : a.polygon)
            if (glm::dot(b.normal, v - b.centroid) < 0.0) return false;
        return true;
    }

    // The unoccluded F_ab = (1/A_a) int_a F_dA(x)->b dA_x, Lambert's exact point-to-polygon F
    // integrated over a. gather=leaf: a Gauss rule over a (receiverCubature), or the exact double
    // integral (core/form_factor_math.h, to about 1e-10) where a straddles b's plane. gather=node:
    // the mean at the points (c + v_k) / 2 of a's part in front of b's plane (c its centre, v_k its
    // vertices), times that part's share of A_a: a rule that integrates only linear F exactly, off
    // by 5.7e-4 in the furnace's mean row sum (the Gauss rule: 9e-6).
    double unoccludedFormFactor(const Node& a, const Node& b) const {
        if (leaf_rows_) return inFront(a, b) ? receiverCubature(a, b) : exactFormFactor(a.polygon, b.polygon);
        const bool inside = inFront(a, b);
        std::vector<Vec3> clipped;  // allocated only for a receiver that straddles b's plane
        if (!inside) clipped = clipToHalfSpace(a.polygon, b.centroid, b.normal);
        const std::vector<Vec3>& part = inside ? a.polygon : clipped;
        if (part.size() < 3) return 0.0;
        const double part_area = inside ? a.area : polygonArea(part);
        if (!(part_area > 0.0)) return 0.0;
        const Vec3 centre = inside ? a.centroid : polygonCentroid(part);
        double sum = 0.0;
        for (const Vec3& v : part)
            sum += pointToPolygonFormFactor(0.5 * (centre + v), a.normal, b.polygon.data(), b.polygon.size(), b.normal, b.centroid);
        return sum * (part_area / a.area) / double(part.size());
    }

    // (1/A_p) int_p F_dA(x)->q dA_x by a rule over p (wholly in front of q's plane): a quadrilateral
    // by 2 x 2 Gauss-Legendre points of its bilinear map (weights times the map's Jacobian), a
    // triangle by the degree-2 rule at barycentric (2/3, 1/6, 1/6) and its permutations, any other
    // polygon as the triangles of a fan from its centroid.
    double receiverCubature(const Node& a, const Node& b) const {
        auto at = [&](const Vec3& x) {
            return pointToPolygonFormFactor(x, a.normal, b.polygon.data(), b.polygon.size(), b.normal, b.centroid);
        };
        const std::vector<Vec3>& v = a.polygon;
        double sum = 0.0, weights = 0.0;
        auto triangle = [&](const Vec3& x0, const Vec3& x1, const Vec3& x2) {
            const double w = 0.5 * glm::length(glm::cross(x1 - x0, x2 - x0));
            for (int k = 0; k < 3; ++k) {
                const Vec3& major = k == 0 ? x0 : k == 1 ? x1 : x2;
                sum += w * at((2.0 / 3.0 - 1.0 / 6.0) * major + (1.0 / 6.0) * (x0 + x1 + x2));  // (2/3, 1/6, 1/6)
            }
            weights += 3.0 * w;
        };
        if (v.size() == 3) {
            triangle(v[0], v[1], v[2]);
        } else if (v.size() == 4) {
            constexpr double g = 0.21132486540518711775;  // (1 - 1/sqrt(3)) / 2
            for (const double s : {g, 1.0 - g})
                for (const double t : {g, 1.0 - g}) {
                    const Vec3 x = (1.0 - s) * (1.0 - t) * v[0] + s * (1.0 - t) * v[1] + s * t * v[2] + (1.0 - s) * t * v[3];
                    const Vec3 du = (1.0 - t) * (v[1] - v[0]) + t * (v[2] - v[3]);
                    const Vec3 dv = (1.0 - s) * (v[3] - v[0]) + s * (v[2] - v[1]);
                    const double w = glm::length(glm::cross(du, dv));  // the map's Jacobian
                    sum += w * at(x), weights += w;
                }
        } else {
            for (std::size_t k = 0; k < v.size(); ++k) triangle(a.centroid, v[k], v[(k + 1) % v.size()]);
        }
        return weights > 0.0 ? sum / weights : 0.0;
    }

    // The fraction of rays between random points of p and q that nothing blocks.
    // `traced`: whether rays were traced (false: the occlusion analysis shows nothing can block).
    double visibility(int p, int q, bool& traced) {
        const Node& a = nodes_[std::size_t(p)];
        const Node& b = nodes_[std::size_t(q)];
        const Mesh& mesh = system_->mesh;
        traced = false;
        if (occlusion_ && !occlusion_->mayBeBlocked(mesh.elements[std::size_t(a.root)].polygon, mesh.elements[std::size_t(b.root)].polygon))
            return 1.0;
        traced = true;
        const ElementSampler &from = samplers_[std::size_t(p)], &to = samplers_[std::size_t(q)];
        Rng rng(seed_, (std::uint64_t(std::uint32_t(p)) << 32) | std::uint32_t(q));
        const Vec3 shift_a = a.normal * rays_->offset() - rays_->centre();
        const Vec3 shift_b = b.normal * rays_->offset() - rays_->centre();
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        alignas(64) RTCRay16 packet;
        alignas(64) int valid[16];
        double weight[16];
        const int side = std::max(1, int(std::sqrt(double(visibility_rays_)))), cells = side * side;
        std::array<int, 1024> order;  // a random pairing of the two grids' cells (cells <= visibility_rays <= 1024)
        for (int c = 0; c < cells; ++c) order[std::size_t(c)] = c;
        for (int c = cells - 1; c > 0; --c) std::swap(order[std::size_t(c)], order[std::size_t(rng.nextUint() % std::uint32_t(c + 1))]);
        double open = 0.0, total = 0.0;  // sums of the point-pair kernel over open and over all pairs
        std::uint64_t rays_traced = 0;
        for (int done = 0; done < visibility_rays_; done += 16) {
            const int count = std::min(16, visibility_rays_ - done);
            for (int k = 0; k < 16; ++k) {
                // Stratified: ray i takes cell i of a g x g grid over p, and cell order[i] over q.
                const int i = done + k;
                double u[4];
                for (double& v : u) v = rng.uniform();
                if (i < cells) {
                    u[0] = (double(i % side) + u[0]) / double(side), u[1] = (double(i / side) + u[1]) / double(side);
                    u[2] = (double(order[std::size_t(i)] % side) + u[2]) / double(side);
                    u[3] = (double(order[std::size_t(i)] / side) + u[3]) / double(side);
                }
                const Vec3 x = from.sample(u[0], u[1]);
                const Vec3 y = to.sample(u[2], u[3]);
                // Only pairs that face each other carry energy: weight cos cos / (pi r^2).
                weight[k] = k < count ? pointPairKernel(x, a.normal, y, b.normal) : 0.0;
                valid[k] = weight[k] > 0.0 ? -1 : 0;
                const Vec3 from_local = x + shift_a, to_local = y + shift_b;  // ends lifted off both surfaces
                packet.org_x[k] = float(from_local.x), packet.org_y[k] = float(from_local.y), packet.org_z[k] = float(from_local.z);
                packet.dir_x[k] = float(to_local.x - from_local.x), packet.dir_y[k] = float(to_local.y - from_local.y);
                packet.dir_z[k] = float(to_local.z - from_local.z);
                packet.tnear[k] = 0.0f, packet.tfar[k] = 1.0f, packet.time[k] = 0.0f;
                packet.mask[k] = 0xFFFFFFFFu, packet.id[k] = 0, packet.flags[k] = 0;
            }
            rtcOccluded16(valid, rays_->handle(), &context, &packet);
            for (int k = 0; k < count; ++k) {
                if (!valid[k]) continue;
                total += weight[k];
                open += packet.tfar[k] >= 0.0f ? weight[k] : 0.0;  // Embree sets tfar = -inf when blocked
                ++rays_traced;
            }
        }
        visibility_traced_.fetch_add(rays_traced, std::memory_order_relaxed);
        // V = sum_open w / sum w: the kernel-weighted fraction, the ratio F_occluded / F_unoccluded
        // of the pairs drawn (no pair facing: the estimate of F itself is about 0, keep it).
        return total > 0.0 ? open / total : 1.0;
    }

    // The oracle's verdict on the link p <- q: -1 to keep it, else the node to split, by default
    // the larger end (Hanrahan et al.; the one that can be split where only one can).
    // The BF oracle: the power the link brings to p, to be reflected, against epsilon x the emitted power.
    // The variation oracle: the power the link may bring wrongly, by treating F as one number over
    // p (its uncertainty) and B_q as one number over q (its children's spread), against the same;
    // where the spread's part is the larger and q has children, q is split (what resolves B_q:
    // splitting p would only share the same error out among p's children).
    int splitChoice(int p, const Link& link) const {
        const int q = link.source;
        if (!splittable(p) && !splittable(q)) return -1;
        const int larger = splittable(p) && (!splittable(q) || nodes_[std::size_t(p)].area >= nodes_[std::size_t(q)].area) ? p : q;
        if (variation_oracle_) {
            const Rgb& rho = reflectance(p);
            const Rgb& b = radiosity_[std::size_t(q)];
            double spread = 0.0;  // max_c |B_child - B_q|, 0 while q is a leaf
            const Node& source = nodes_[std::size_t(q)];
            for (int c = source.first_child; c < source.first_child + source.children; ++c) {
                const Rgb d = radiosity_[std::size_t(c)] - b;
                spread = std::max({spread, rho.r * std::abs(d.r), rho.g * std::abs(d.g), rho.b * std::abs(d.b)});
            }
            const double by_f = std::max({rho.r * b.r, rho.g * b.g, rho.b * b.b}) * double(link.uncertainty);
            const double by_b = spread * link.form_factor;
            if ((by_f + by_b) * nodes_[std::size_t(p)].area <= epsilon_ * power_) return -1;  // wrong <= epsilon Phi
            return by_b > by_f && source.children > 0 && splittable(q) ? q : larger;
        }
        // Wholly visible: F; partly or not at all (as far as the rays saw): the unoccluded F.
        const double form_factor = link.form_factor < double(link.unoccluded) * 0.999 ? double(link.unoccluded) : link.form_factor;
        const Rgb reflected = reflectance(p) * radiosity_[std::size_t(q)];
        const double brought = std::max({reflected.r, reflected.g, reflected.b}) * form_factor * nodes_[std::size_t(p)].area;
        return brought > epsilon_ * power_ ? larger : -1;
    }

    void split(int node) {
        if (nodes_[std::size_t(node)].children > 0) return;
        const std::vector<std::vector<Vec3>> parts = splitPolygon(nodes_[std::size_t(node)].polygon);
        const int first = int(nodes_.size());
        for (const std::vector<Vec3>& part : parts) {
            Node child;
            child.polygon = part;
            child.area = polygonArea(part);
            child.centroid = polygonCentroid(part);
            child.normal = nodes_[std::size_t(node)].normal;
            child.root = nodes_[std::size_t(node)].root;
            child.parent = node;
            child.level = nodes_[std::size_t(node)].level + 1;
            samplers_.emplace_back(child.polygon);
            nodes_.push_back(std::move(child));
            changed_.push_back(1);
            radiosity_.push_back(radiosity_[std::size_t(node)]);  // a child starts at its parent's B
        }
        nodes_[std::size_t(node)].first_child = first;
        nodes_[std::size_t(node)].children = int(parts.size());
    }

    // A link still to be judged by the oracle: kept by its receiver, or split.
    struct Candidate {
        int receiver;
        Link link;
    };

    // makeLink for every (receiver, source) pair, in parallel (nodes are only read); the pairs
    // that can see each other, in the pairs' order.
    std::vector<Candidate> evaluateLinks(const std::vector<std::pair<int, int>>& pairs) {
        std::vector<Link> links(pairs.size());
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pairs.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
            FlushDenormalsGuard denormals;
            for (std::size_t k = r.begin(); k != r.end(); ++k) links[k] = makeLink(pairs[k].first, pairs[k].second);
        });
        std::vector<Candidate> out;
        for (std::size_t k = 0; k < pairs.size(); ++k)
            if (links[k].unoccluded > 0.0f) out.push_back({pairs[k].first, links[k]});
        return out;
    }

    // The oracle over the candidates, breadth first: a link it keeps goes to its receiver (even
    // when hidden: a later pass may refine it); a link it splits is replaced by links between the
    // larger end's children and the other end, judged in the next round. The splits are made in
    // the candidates' order (so the nodes are numbered the same on any thread count), the new
    // links' form factors and visibility computed in parallel. The links kept are those the
    // depth-first recursion of the paper keeps: the oracle reads only the link, B and Phi.
    void refine(std::vector<Candidate> candidates) {
        while (!candidates.empty()) {
            system_->run().throwIfCancelled();
            std::vector<std::pair<int, int>> children;
            for (const Candidate& c : candidates) {
                const int p = c.receiver, q = c.link.source;
                const int node = splitChoice(p, c.link);
                if (node < 0) {
                    // Kept; with the variation oracle a link the rays saw wholly hidden is not stored
                    // (it carries nothing; BF keeps it for a later pass, which may refine it by its unoccluded F).
                    if (!(variation_oracle_ && c.link.form_factor == 0.0)) nodes_[std::size_t(p)].links.push_back(c.link);
                    changed_[std::size_t(p)] = 1;
                    continue;
                }
                const bool split_receiver = node == p;
                split(node);
                const int first = nodes_[std::size_t(node)].first_child, count = nodes_[std::size_t(node)].children;
                for (int child = first; child < first + count; ++child)
                    children.emplace_back(split_receiver ? child : p, split_receiver ? q : child);
            }
            candidates = evaluateLinks(children);
        }
    }

    // One pass of the oracle over every link with the current B; true if any link was split.
    bool refinePass() {
        std::vector<Candidate> split_now;
        const std::size_t existing = nodes_.size();
        for (std::size_t p = 0; p < existing; ++p) {
            std::vector<Link> links = std::move(nodes_[p].links);
            nodes_[p].links.clear();
            for (const Link& link : links) {
                if (splitChoice(int(p), link) >= 0) split_now.push_back({int(p), link}), changed_[p] = 1;
                else nodes_[p].links.push_back(link);
            }
        }
        refine(split_now);
        return !split_now.empty();
    }

    // g_p = rho_p sum_links F_pq B_q for every node of root r's tree (gathered_ holds it).
    void gatherTree(int r, const std::vector<Rgb>& radiosity) {
        std::vector<int> stack{r};
        while (!stack.empty()) {
            const int p = stack.back();
            stack.pop_back();
            gatherNode(p, radiosity);
            const Node& node = nodes_[std::size_t(p)];
            for (int c = node.first_child; c < node.first_child + node.children; ++c) stack.push_back(c);
        }
    }
    // gather=leaf: a leaf gathers through its row (its own links and its ancestors', at its own F);
    // an inner node gathers nothing itself.
    void gatherNode(int p, const std::vector<Rgb>& radiosity) {
        Rgb sum(0.0);
        if (!leaf_rows_)  // gather=node: every node through its own links, pushed down to its leaves
            for (const Link& link : nodes_[std::size_t(p)].links) sum += link.form_factor * radiosity[std::size_t(link.source)];
        for (const Gather& g : rows_[std::size_t(p)]) sum += g.form_factor * radiosity[std::size_t(g.source)];
        gathered_[std::size_t(p)] = reflectance(p) * sum;
    }

    // The leaves' rows: each link a <- q of a leaf p or of one of its ancestors a, at p's own
    // F_pq = F_pq^unoccluded V_aq (the link's visibility): S_p = sum of the row's F is then p's own
    // unoccluded row sum to the sources linked, a partition of the scene: exactly 1 in a closed
    // scene, so no leaf gathers more than its hemisphere. Pushing the parent's F_aq down instead
    // gives every leaf of a the mean over a: leaves in a corner gathered up to 1.3 on the furnace.
    // Only the rows of leaves whose links or ancestors' links changed since are built again.
    void buildRows() {
        rows_.resize(nodes_.size());
        if (!leaf_rows_) return;
        for (std::size_t a = 0; a < nodes_.size(); ++a)
            if (nodes_[a].children > 0) std::vector<Gather>().swap(rows_[a]);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves_.size(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
            FlushDenormalsGuard denormals;
            for (std::size_t k = r.begin(); k != r.end(); ++k) {
                const int p = leaves_[k];
                bool changed = false;
                for (int a = p; a >= 0 && !changed; a = nodes_[std::size_t(a)].parent) changed = changed_[std::size_t(a)] != 0;
                if (!changed) continue;
                std::vector<Gather>& row = rows_[std::size_t(p)];
                row.clear();
                for (int a = p; a >= 0; a = nodes_[std::size_t(a)].parent)
                    for (const Link& link : nodes_[std::size_t(a)].links) {
                        if (!(link.form_factor > 0.0)) continue;
                        if (a == p) {
                            row.push_back({link.source, link.form_factor});
                            continue;
                        }
                        const double visible = std::min(1.0, link.form_factor / double(link.unoccluded));  // V_aq
                        const double f = unoccludedFormFactor(nodes_[std::size_t(p)], nodes_[std::size_t(link.source)]);
                        if (f > 0.0) row.push_back({link.source, f * visible});
                    }
                leaf_evaluations_.fetch_add(row.size(), std::memory_order_relaxed);
            }
        });
        std::fill(changed_.begin(), changed_.end(), 0);
    }

    // Push the gathered radiosity down (plus what the ancestors gathered), pull area means up.
    Rgb pushPull(int p, Rgb down, std::vector<Rgb>& out) {
        const Node& node = nodes_[std::size_t(p)];
        down += gathered_[std::size_t(p)];
        if (node.children == 0) return out[std::size_t(p)] = emission(p) + down;  // B_leaf = E + sum of g above
        Rgb sum(0.0);
        double area = 0.0;
        for (int c = node.first_child; c < node.first_child + node.children; ++c) {
            sum += nodes_[std::size_t(c)].area * pushPull(c, down, out);
            area += nodes_[std::size_t(c)].area;
        }
        return out[std::size_t(p)] = sum / area;  // B_node = sum A_c B_c / A_node
    }

    void pushPullAll(std::vector<Rgb>& out) {
        gathered_.assign(nodes_.size(), Rgb(0.0));
        out.resize(nodes_.size());
        for (int r = 0; r < roots(); ++r) pushPull(r, Rgb(0.0), out);
    }

    // next = K(B), one Jacobi sweep from the current B (every root's tree in parallel), and
    // the residual r = K(B) - B on the leaves.
    void evaluate(SolverState& state) {
        gathered_.resize(nodes_.size());
        next_.resize(nodes_.size());
        tbb::parallel_for(tbb::blocked_range<int>(0, roots()), [&](const tbb::blocked_range<int>& range) {
            for (int r = range.begin(); r != range.end(); ++r) {
                gatherTree(r, radiosity_);
                pushPull(r, Rgb(0.0), next_);
            }
        });
        publish(state);
    }

    // The leaves' values into the state (and, when the leaves changed, their mesh).
    void publish(SolverState& state) {
        if (next_.size() != nodes_.size()) {  // before the first evaluation: K(B) not known yet
            next_ = radiosity_;
            gathered_.assign(nodes_.size(), Rgb(0.0));
            tbb::parallel_for(tbb::blocked_range<int>(0, roots()), [&](const tbb::blocked_range<int>& range) {
                for (int r = range.begin(); r != range.end(); ++r) {
                    gatherTree(r, radiosity_);
                    pushPull(r, Rgb(0.0), next_);
                }
            });
        }
        state.mesh = leaf_mesh_;
        state.radiosity.resize(leaves_.size());
        state.residual.resize(leaves_.size());
        double emitted = 0.0;
        for (std::size_t k = 0; k < leaves_.size(); ++k) {
            const std::size_t p = std::size_t(leaves_[k]);
            state.radiosity[k] = radiosity_[p];
            state.residual[k] = next_[p] - radiosity_[p];  // r = E + K_rho B - B on the hierarchy
            const Rgb e = emission(int(p));
            emitted += nodes_[p].area * (e.r + e.g + e.b);
        }
        double norm = 0.0;
        for (std::size_t k = 0; k < leaves_.size(); ++k) {
            const Rgb& r = state.residual[k];
            norm += nodes_[std::size_t(leaves_[k])].area * (std::abs(r.r) + std::abs(r.g) + std::abs(r.b));
        }
        state.residual_norm = emitted > 0.0 ? norm / emitted : 0.0;
    }

    // The leaves as a mesh: points welded per surface where they coincide on planes within the
    // mesh builder's crease angle, T-vertices anchored to the edge they lie on.
    void rebuildLeaves() {
        const Mesh& mesh = system_->mesh;
        leaves_.clear();
        for (int r = 0; r < roots(); ++r) collectLeaves(r);
        auto leaves = std::make_shared<Mesh>();
        leaves->surfaces = mesh.surfaces;
        leaves->polygons = mesh.polygons;
        leaves->boundaries = mesh.boundaries;
        std::map<std::tuple<int, double, double, double>, std::vector<std::pair<int, Vec3>>> welded;
        const double crease = std::cos(30.0 * 3.14159265358979323846 / 180.0);
        auto find = [&](int surface, const Vec3& at, const Vec3& normal) -> int {
            auto it = welded.find({surface, at.x, at.y, at.z});
            if (it == welded.end()) return -1;
            for (const auto& [id, n] : it->second)
                if (glm::dot(n, normal) >= crease) return id;
            return -1;
        };
        for (int p : leaves_) {
            const Node& node = nodes_[std::size_t(p)];
            const Element& root = mesh.elements[std::size_t(node.root)];
            Element e;
            e.surface = root.surface, e.polygon = root.polygon, e.parent = node.root;
            e.normal = node.normal, e.centroid = node.centroid, e.area = node.area;
            e.reflectance = root.reflectance, e.emission = root.emission;
            for (const Vec3& v : node.polygon) {
                int id = find(root.surface, v, node.normal);
                if (id < 0) {
                    id = int(leaves->points.size());
                    leaves->points.push_back(v);
                    welded[{root.surface, v.x, v.y, v.z}].push_back({id, node.normal});
                }
                e.vertex_ids.push_back(id);
            }
            leaves->elements.push_back(std::move(e));
        }
        // T-vertices: a point at the midpoint of a leaf's edge belongs to smaller neighbours.
        std::vector<std::pair<double, Anchor>> anchors;
        std::vector<std::array<int, 3>> edges;  // (a, b, surface) still to look at
        for (const Element& e : leaves->elements) {
            const std::size_t n = e.vertex_ids.size();
            for (std::size_t k = 0; k < n; ++k) edges.push_back({e.vertex_ids[k], e.vertex_ids[(k + 1) % n], int(&e - leaves->elements.data())});
        }
        while (!edges.empty()) {
            const auto [a, b, element] = edges.back();
            edges.pop_back();
            const Element& e = leaves->elements[std::size_t(element)];
            const Vec3 pa = leaves->points[std::size_t(a)], pb = leaves->points[std::size_t(b)];
            const int m = find(e.surface, 0.5 * (pa + pb), e.normal);
            if (m < 0 || m == a || m == b) continue;
            anchors.push_back({glm::length(pb - pa), Anchor{m, a, b, 0.5}});
            edges.push_back({a, m, element});
            edges.push_back({m, b, element});
        }
        std::stable_sort(anchors.begin(), anchors.end(), [](const auto& x, const auto& y) { return x.first > y.first; });  // coarsest first
        for (const auto& [length, anchor] : anchors) leaves->anchors.push_back(anchor);
        leaf_mesh_ = std::move(leaves);
        buildRows();
        warnIfCreatingEnergy();
    }

    // A leaf whose links gather through form factors summing to more than 1 gathers more than its
    // hemisphere: the links create energy (B = E / (1 - rho S) near rho = 1). Said once per solve.
    void warnIfCreatingEnergy() {
        if (warned_) return;
        const double most = linkSums().gathered_max;
        if (!(most > 1.0 + kEnergyTolerance)) return;
        warned_ = true;
        std::ostringstream msg;
        msg.precision(4);
        msg << "hierarchical: some leaves gather through form factors that sum to " << most
            << " (> 1): the links create energy, which 1 / (1 - rho) multiplies near rho = 1";
        if (!leaf_rows_) msg << "; gather=leaf conserves it per element";
        system_->run().warning(msg.str());
    }
    void collectLeaves(int p) {
        const Node& node = nodes_[std::size_t(p)];
        if (node.children == 0) {
            leaves_.push_back(p);
            return;
        }
        for (int c = node.first_child; c < node.first_child + node.children; ++c) collectLeaves(c);
    }

    double epsilon_, min_area_fraction_;
    int visibility_rays_;
    bool gauss_seidel_;
    int max_refinements_;
    double tolerance_;
    bool variation_oracle_, leaf_rows_;
    std::int64_t seed_parameter_, max_root_links_;
    mutable const Mesh* fits_checked_ = nullptr;  // the mesh checkFits() passed (the driver's, before init)
    mutable std::size_t fits_checked_size_ = 0;

    RadiositySystem* system_ = nullptr;
    std::uint64_t seed_ = 1;
    const EmbreeScene* rays_ = nullptr;
    std::unique_ptr<EmbreeScene> own_rays_;
    const OcclusionAnalysis* occlusion_ = nullptr;
    double min_area_ = 0.0, power_ = 0.0, scene_area_ = 0.0;
    std::vector<Node> nodes_;
    std::vector<ElementSampler> samplers_;  // per node: uniform points on its polygon (visibility rays)
    std::vector<Rgb> radiosity_, gathered_, next_;  // per node: B, g, K(B)
    std::vector<std::vector<Gather>> rows_;         // per node: a leaf's row (empty for inner nodes)
    std::vector<char> changed_;                     // per node: links changed since the rows were built
    std::vector<int> leaves_;
    std::shared_ptr<const Mesh> leaf_mesh_;
    int passes_ = 0;
    bool refining_ = true;
    bool warned_ = false;  // warnIfCreatingEnergy said it in this solve
    double refinement_s_ = 0.0;
    std::atomic<std::uint64_t> evaluations_{0}, visibility_traced_{0}, leaf_evaluations_{0};  // counted from the refinement's threads
};

}  // namespace rad

RAD_REGISTER_SOLVER(rad::Hierarchical, "hierarchical",
                    "hierarchical radiosity: quadtrees over the elements, links refined by BF (Hanrahan et al. 1991)",
                    rad::hierarchicalParams())
