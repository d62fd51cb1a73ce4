// The conservative occlusion analysis: convex rooms have no possibly blocked pairs, the
// Cornell box's blocks and the shadow plates' blocker make some; the tree-pruned analysis
// gives exactly what testing every third polygon gives, on every shipped scene, and so do
// its rows made on demand and its scene-level answer (with and without rays).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>

#include "core/context.h"
#include "core/errors.h"
#include "core/geometry.h"
#include "core/occlusion.h"
#include "formfactors/embree_scene.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace rad {
namespace {

// ---- The reference: the analysis as it was before the bounding-volume hierarchy (cubic
// in the number of polygons), kept here unchanged but for `rows`: only the rows P listed
// are computed (all when empty), so that large scenes can be checked on a sample.
namespace reference {

struct Patch {
    int polygon = 0;
    std::vector<Vec3> points;
    Vec3 normal{0.0}, anchor{0.0}, lo{INFINITY}, hi{-INFINITY};
    std::size_t elements = 0;
};

bool allOnOneSide(const std::vector<Vec3>& a, const std::vector<Vec3>& b, const Vec3& n, const Vec3& p,
                  double eps) {
    bool front = false, back = false;
    for (const auto* set : {&a, &b})
        for (const Vec3& v : *set) {
            const double d = glm::dot(n, v - p);
            front |= d > eps;
            back |= d < -eps;
        }
    return !(front && back);
}

bool someInFront(const std::vector<Vec3>& points, const Vec3& n, const Vec3& p, double eps) {
    return std::any_of(points.begin(), points.end(), [&](const Vec3& v) { return glm::dot(n, v - p) > eps; });
}

OcclusionSummary analyse(const Mesh& mesh, const std::vector<int>& rows = {}) {
    std::vector<Patch> patches(mesh.polygons.size());
    for (const Element& e : mesh.elements) ++patches[std::size_t(e.polygon)].elements;
    for (std::size_t p = 0; p < patches.size(); ++p) {
        Patch& patch = patches[p];
        patch.polygon = int(p);
        patch.points = mesh.polygons[p].vertices;
        for (const Vec3& x : patch.points) { patch.lo = glm::min(patch.lo, x); patch.hi = glm::max(patch.hi, x); }
        patch.normal = polygonUnitNormal(patch.points);
        patch.anchor = patch.points.front();
    }
    patches.erase(std::remove_if(patches.begin(), patches.end(), [](const Patch& p) { return p.elements == 0; }),
                  patches.end());

    Vec3 lo(INFINITY), hi(-INFINITY);
    for (const Patch& p : patches) { lo = glm::min(lo, p.lo); hi = glm::max(hi, p.hi); }
    const double extent = std::max(glm::length(hi - lo), 1e-300);
    const double eps = 1e-9 * extent;
    const double graze = 5e-3 * extent;

    OcclusionSummary summary;
    summary.polygon_pair_blocked.assign(mesh.polygons.size(), std::vector<bool>(mesh.polygons.size(), false));
    for (std::size_t a = 0; a < patches.size(); ++a) {
        if (!rows.empty() && std::find(rows.begin(), rows.end(), patches[a].polygon) == rows.end()) continue;
        for (std::size_t b = 0; b < patches.size(); ++b) {
            if (a == b) continue;
            const Patch &P = patches[a], &Q = patches[b];
            if (!someInFront(Q.points, P.normal, P.anchor, eps) || !someInFront(P.points, Q.normal, Q.anchor, eps))
                continue;
            const std::size_t pairs = P.elements * Q.elements;
            summary.facing_pairs += pairs;
            const Vec3 box_lo = glm::min(P.lo, Q.lo) + eps, box_hi = glm::max(P.hi, Q.hi) - eps;
            for (std::size_t c = 0; c < patches.size(); ++c) {
                if (c == a || c == b) continue;
                const Patch& R = patches[c];
                if (allOnOneSide(P.points, Q.points, R.normal, R.anchor, graze)) continue;
                std::vector<Vec3> hull = clipToHalfSpace(R.points, P.anchor + P.normal * eps, P.normal);
                hull = clipToHalfSpace(hull, Q.anchor + Q.normal * eps, Q.normal);
                bool inside = false;
                for (const Vec3& v : hull)
                    inside |= glm::all(glm::greaterThan(v, box_lo)) && glm::all(glm::lessThan(v, box_hi));
                if (!inside && !hull.empty()) {
                    Vec3 rlo(INFINITY), rhi(-INFINITY);
                    for (const Vec3& v : hull) { rlo = glm::min(rlo, v); rhi = glm::max(rhi, v); }
                    inside = glm::all(glm::lessThan(rlo, box_hi)) && glm::all(glm::greaterThan(rhi, box_lo));
                }
                if (inside) {
                    summary.possibly_blocked += pairs;
                    summary.polygon_pair_blocked[std::size_t(P.polygon)][std::size_t(Q.polygon)] = true;
                    break;
                }
            }
        }
    }
    return summary;
}

}  // namespace reference

OcclusionSummary analyse(const Scene& scene, const std::string& mesher) {
    auto driver = test::makeDriver(scene, mesher, "exact", "southwell");
    return analyseOcclusion(driver->mesh());
}

Scene shipped(const std::string& name) {
    return loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/" + name + "/" + name + ".json");
}

// Every scene file shipped under scenes/ (references left out), sorted.
std::vector<std::string> shippedSceneFiles() {
    std::vector<std::string> files;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(std::string(RAD_SOURCE_DIR) + "/scenes")) {
        const std::string name = entry.path().filename().string();
        if (entry.is_regular_file() && entry.path().extension() == ".json" &&
            name.find("reference.json") == std::string::npos)
            files.push_back(entry.path().string());
    }
    std::sort(files.begin(), files.end());
    return files;
}

TEST(Occlusion, ConvexRoomsHaveNoBlockedPairs) {
    const auto cube = analyse(test::boxRoom(0.5, 1.0, 0.0), "uniform:max_edge=0.5");
    EXPECT_EQ(cube.facing_pairs, 24u * 20u);  // 24 elements, each faces the 20 not on its own face
    EXPECT_EQ(cube.possibly_blocked, 0u);
    // The measured Cornell box is nearly convex: its red wall is 3.2 mm out of plane.
    EXPECT_EQ(analyse(shipped("cornell_box_empty"), "none").possibly_blocked, 0u);
    EXPECT_EQ(analyse(shipped("parallel_squares"), "none").possibly_blocked, 0u);
}

TEST(Occlusion, BlockersAreFound) {
    EXPECT_GT(analyse(shipped("cornell_box"), "none").possibly_blocked, 0u);
    const auto plates = analyse(shipped("shadow_plates"), "none");
    EXPECT_GT(plates.possibly_blocked, 0u);
    // Emitter -> receiver and back: the blocker lies between them.
    EXPECT_GE(plates.possibly_blocked, 2u);
}

// The tree only prunes: on every shipped scene the table is the reference's, entry for
// entry. Scenes of up to 300 polygons are compared whole; larger ones (the real scenes)
// on a sample of rows of the table.
// Sanitizer builds (several times slower) leave the teapot box's sampled rows to the release build.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr std::size_t kLargestCheckedScene = 300;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr std::size_t kLargestCheckedScene = 300;
#else
constexpr std::size_t kLargestCheckedScene = 40000;
#endif
#else
constexpr std::size_t kLargestCheckedScene = 40000;
#endif

TEST(Occlusion, SameAsTestingEveryPolygonOnEveryShippedScene) {
    const auto files = shippedSceneFiles();
    ASSERT_GE(files.size(), 10u);
    for (const std::string& file : files) {
        SCOPED_TRACE(file);
        const Scene scene = loadScene(file);
        // Lucy's box (33,343 polygons) is checked too, on its sampled rows (the analysis takes
        // about 15 s there on 2 cores; each reference row a few seconds).
        if (scene.polygons.size() > kLargestCheckedScene) continue;
        std::vector<std::string> meshers = {"none"};
        if (scene.pipeline.mesher && scene.polygons.size() <= 200) meshers.push_back(*scene.pipeline.mesher);
        for (const std::string& mesher : meshers) {
            SCOPED_TRACE(mesher);
            auto driver = test::makeDriver(scene, mesher, "exact", "southwell");
            const Mesh& mesh = driver->mesh();
            const OcclusionSummary fast = analyseOcclusion(mesh);
            const std::size_t n = mesh.polygons.size();
            std::vector<int> rows;
            if (n > 300)  // the reference is cubic: a sample of 8 rows, spread over the file
                for (std::size_t p = 0; p < n; p += n / 8) rows.push_back(int(p));
            const OcclusionSummary slow = reference::analyse(mesh, rows);
            ASSERT_EQ(fast.polygon_pair_blocked.size(), n);
            if (rows.empty()) {
                EXPECT_EQ(fast.facing_pairs, slow.facing_pairs);
                EXPECT_EQ(fast.possibly_blocked, slow.possibly_blocked);
                EXPECT_EQ(fast.polygon_pair_blocked, slow.polygon_pair_blocked);
            } else {
                for (int p : rows)
                    EXPECT_EQ(fast.polygon_pair_blocked[std::size_t(p)], slow.polygon_pair_blocked[std::size_t(p)])
                        << "row " << p;
            }
            // The rows made on demand: the same entries (every row of a small scene, else the sample).
            const OcclusionAnalysis lazy(mesh);
            std::vector<int> lazy_rows = rows;
            if (rows.empty())
                for (std::size_t p = 0; p < n; ++p) lazy_rows.push_back(int(p));
            for (int p : lazy_rows) {
                std::vector<bool> row(n);
                for (std::size_t q = 0; q < n; ++q) row[q] = lazy.mayBeBlocked(p, int(q));
                EXPECT_EQ(row, fast.polygon_pair_blocked[std::size_t(p)]) << "row " << p;
                const bool any = std::find(row.begin(), row.end(), true) != row.end();
                EXPECT_EQ(lazy.anyBlockedFrom(p), any) << "row " << p;
            }
            EXPECT_LE(lazy.rowsComputed(), lazy_rows.size());
            // The scene-level answer, by rows alone and with rays first: the table's.
            const EmbreeScene rays(mesh);
            for (const EmbreeScene* with : {static_cast<const EmbreeScene*>(nullptr), &rays}) {
                const OcclusionAnalysis scene_level(mesh);
                const SceneOcclusion answer = scene_level.sceneLevel(nullptr, with);
                EXPECT_EQ(answer.possibly_blocked, fast.possibly_blocked > 0) << (with ? "rays" : "rows");
                EXPECT_EQ(scene_level.rowsComputed(), 0u);  // no row of the table is kept for it
                if (answer.possibly_blocked) {
                    // The pair it found is one the table says may be blocked (one way or the other).
                    ASSERT_GE(answer.polygon_a, 0);
                    EXPECT_TRUE(fast.mayBeBlocked(answer.polygon_a, answer.polygon_b) ||
                                fast.mayBeBlocked(answer.polygon_b, answer.polygon_a));
                    EXPECT_NE(answer.blocker, answer.polygon_a);
                    EXPECT_NE(answer.blocker, answer.polygon_b);
                } else {
                    EXPECT_TRUE(answer.complete);
                    EXPECT_EQ(answer.facing_pairs, fast.facing_pairs);
                }
            }
        }
    }
}

// A context that records its progress reports: all named "occlusion"? the furthest fraction.
struct ProgressProbe {
    RunContext context;
    std::mutex lock;  // reports come from the worker threads
    double last = -1.0;
    bool named = true;
    ProgressProbe() {
        context.progress = [this](const std::string& stage, double fraction) {
            const std::lock_guard<std::mutex> hold(lock);
            named &= stage == "occlusion";
            last = std::max(last, fraction);
        };
    }
};

TEST(Occlusion, ReportsProgressAndCanBeCancelled) {
    auto driver = test::makeDriver(shipped("cornell_box"), "none", "exact", "southwell");
    ProgressProbe probe;
    const OcclusionSummary with = analyseOcclusion(driver->mesh(), &probe.context);
    EXPECT_TRUE(probe.named);
    EXPECT_EQ(probe.last, 1.0);
    EXPECT_EQ(with.polygon_pair_blocked, analyseOcclusion(driver->mesh()).polygon_pair_blocked);
    RunContext cancelled;
    cancelled.cancel.cancel();
    EXPECT_THROW(analyseOcclusion(driver->mesh(), &cancelled), Cancelled);
}

TEST(Occlusion, TheSceneLevelAnswerReportsProgressCanBeCancelledAndKeepsNothingThen) {
    // A convex room: nothing blocks, so every pair is looked at (the slowest case).
    auto driver = test::makeDriver(test::boxRoom(0.5, 1.0, 0.0), "uniform:max_edge=0.25", "exact", "southwell");
    const OcclusionAnalysis analysis(driver->mesh());
    RunContext cancelled;
    cancelled.cancel.cancel();
    EXPECT_THROW(analysis.sceneLevel(&cancelled), Cancelled);
    ProgressProbe probe;
    const SceneOcclusion& answer = analysis.sceneLevel(&probe.context);  // computed now: the cancelled call kept nothing
    EXPECT_TRUE(probe.named);
    EXPECT_EQ(probe.last, 1.0);
    EXPECT_FALSE(answer.possibly_blocked);
    EXPECT_TRUE(answer.complete);
    EXPECT_EQ(answer.facing_pairs, analyseOcclusion(driver->mesh()).facing_pairs);
    EXPECT_EQ(&analysis.sceneLevel(), &answer);  // kept
}

TEST(Occlusion, TheSceneLevelAnswerHoldsNoTableAndRowsCostOneBitAPair) {
    // The teapot box (6,324 triangles): the scene-level answer needs no N x N table, and a row
    // made on demand costs N bits.
    const Scene teapot = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/teapot_box/teapot_box.json");
    auto driver = test::makeDriver(teapot, "none", "exact", "southwell");
    const Mesh& mesh = driver->mesh();
    const std::size_t n = mesh.polygons.size();
    const OcclusionAnalysis analysis(mesh);
    const EmbreeScene rays(mesh);
    EXPECT_TRUE(analysis.sceneLevel(nullptr, &rays).possibly_blocked);
    const double setup = analysis.bytes();
    EXPECT_LT(setup, 1000.0 * double(n));  // a few hundred bytes a polygon (the table: n / 8 bytes a polygon)
    EXPECT_EQ(analysis.rowsComputed(), 0u);
    (void)analysis.mayBeBlocked(0, 1);
    (void)analysis.mayBeBlocked(0, 2);  // the same row
    EXPECT_EQ(analysis.rowsComputed(), 1u);
    // The row's bits, and this thread's memo of the last blockers (4 bytes a polygon) if it had none.
    const double row = double((n + 63) / 64 * 8);
    EXPECT_GE(analysis.bytes() - setup, row);
    EXPECT_LE(analysis.bytes() - setup, row + 4.0 * double(n));
}

}  // namespace
}  // namespace rad
