// The driver's snapshot history bounded in bytes (issue 14, point 1): DriverOptions::history_bytes
// (default a quarter of the memory budget) thins the history as history_capacity does, keeping
// iteration 0, the latest and an even stride between; historyBytes() counts each snapshot's
// vectors and each mesh once.
#include <gtest/gtest.h>

#include "core/driver.h"
#include "scene_builders.h"

namespace rad {
namespace {

// The cube room with rho 0.9: Jacobi needs a few hundred iterations to 1e-12, one snapshot each.
std::unique_ptr<Driver> slowRoom(DriverOptions options) {
    options.snapshot_every = 1;
    return test::makeDriver(test::boxRoom(0.9, 1.0, 0.0), "uniform:max_edge=0.25", "exact",
                            "jacobi:tolerance=1e-12,max_iterations=2000", options);
}

double oneSnapshotVectors(std::size_t n) { return double(sizeof(Snapshot)) + double(sizeof(Rgb)) * double(n); }

TEST(History, BytesCountEachSnapshotsVectorsAndTheSharedMeshOnce) {
    auto driver = slowRoom({});
    const Mesh& mesh = driver->mesh();
    const std::size_t n = mesh.size();
    ASSERT_EQ(n, 96u);  // 6 faces of 4 x 4
    // The mesh's own vectors, at least: elements (with their 4 vertex ids), points, polygons.
    const double floor_bytes = double(n) * double(sizeof(Element) + 4 * sizeof(int)) +
                               double(mesh.points.size() * sizeof(Vec3)) +
                               double(mesh.polygons.size() * sizeof(InputPolygon));
    EXPECT_GE(meshBytes(mesh), floor_bytes);
    EXPECT_LE(meshBytes(mesh), 2.0 * floor_bytes);

    auto a = std::make_shared<Snapshot>(), b = std::make_shared<Snapshot>();
    a->radiosity.assign(n, Rgb(1.0));
    b->radiosity.assign(n, Rgb(1.0));
    b->residual_per_element.assign(n, Rgb(0.0));  // a gathering solver's residual: one more vector
    a->mesh = b->mesh = driver->sharedMesh();
    const double two = historyBytes({a, b});
    EXPECT_DOUBLE_EQ(two, oneSnapshotVectors(n) + oneSnapshotVectors(2 * n) + meshBytes(mesh));
    // Another mesh (a refined run's older one) is counted too.
    auto other = std::make_shared<Mesh>(mesh);
    b->mesh = other;
    EXPECT_DOUBLE_EQ(historyBytes({a, b}), two + meshBytes(*other));
    EXPECT_EQ(historyBytes({}), 0.0);
}

TEST(History, TheDefaultBoundIsAQuarterOfTheMemoryBudget) {
    DriverOptions options;
    options.memory_budget_bytes = 4e6;
    EXPECT_DOUBLE_EQ(slowRoom(options)->historyByteBound(), 1e6);
    options.history_bytes = 123456;
    EXPECT_DOUBLE_EQ(slowRoom(options)->historyByteBound(), 123456.0);
}

TEST(History, ABoundInBytesThinsAsTheCountBoundDoes) {
    // Unbounded first: every iteration's snapshot.
    auto all = slowRoom({});
    const SolveSummary summary = all->solve();
    ASSERT_TRUE(summary.converged);
    ASSERT_GT(summary.iterations, 200);
    const auto full = all->history();
    ASSERT_EQ(full.size(), std::size_t(summary.iterations) + 1);
    EXPECT_DOUBLE_EQ(all->historyBytes(), historyBytes(full));
    const double mesh = meshBytes(all->mesh());
    const double per_snapshot = (historyBytes(full) - mesh) / double(full.size());

    // Room for the mesh and about 40 snapshots.
    DriverOptions options;
    options.history_bytes = mesh + 40.5 * per_snapshot;
    auto bounded = slowRoom(options);
    EXPECT_EQ(bounded->solve().iterations, summary.iterations);  // the bound changes what is kept, not the solve
    const auto kept = bounded->history();
    EXPECT_DOUBLE_EQ(bounded->historyBytes(), historyBytes(kept));
    EXPECT_LE(bounded->historyBytes(), options.history_bytes);
    EXPECT_GT(kept.size(), 20u);  // thinned by halves: between half the room and all of it
    EXPECT_LE(kept.size(), 40u);
    EXPECT_EQ(kept.front()->iteration, 0);
    EXPECT_EQ(kept.back()->iteration, summary.iterations);
    // An even stride between the first and the last, a power of two (the count bound's thinning).
    const long stride = kept[1]->iteration - kept[0]->iteration;
    EXPECT_GE(stride, 8);  // 200+ iterations into at most 40 snapshots
    EXPECT_EQ(stride & (stride - 1), 0) << stride;
    for (std::size_t k = 1; k + 1 < kept.size(); ++k) EXPECT_EQ(kept[k]->iteration - kept[k - 1]->iteration, stride) << k;
    // The kept snapshots are the unbounded run's, value for value (Jacobi is deterministic).
    for (const auto& s : kept) {
        ASSERT_LT(std::size_t(s->iteration), full.size());
        EXPECT_EQ(s->radiosity[0].r, full[std::size_t(s->iteration)]->radiosity[0].r) << s->iteration;
    }

    // The same thinning as a count bound of the same number of snapshots.
    DriverOptions by_count;
    by_count.history_capacity = 40;
    auto counted = slowRoom(by_count);
    counted->solve();
    const auto counted_kept = counted->history();
    ASSERT_EQ(counted_kept.size(), kept.size());
    for (std::size_t k = 0; k < kept.size(); ++k) EXPECT_EQ(counted_kept[k]->iteration, kept[k]->iteration) << k;
}

TEST(History, ABoundSmallerThanOneSnapshotKeepsTheFirstAndTheLatest) {
    DriverOptions options;
    options.history_bytes = 1;  // less than any snapshot
    auto driver = slowRoom(options);
    const SolveSummary summary = driver->solve();
    const auto kept = driver->history();
    ASSERT_EQ(kept.size(), 2u);
    EXPECT_EQ(kept.front()->iteration, 0);
    EXPECT_EQ(kept.back()->iteration, summary.iterations);
    EXPECT_EQ(driver->latest(), kept.back());
}

}  // namespace
}  // namespace rad
