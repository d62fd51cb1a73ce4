// The montecarlo form-factor kernel (kernels/formfactors/montecarlo.cpp): accuracy against
// exact values within the estimators' own errors, the 1/sqrt(N) law of the hemisphere
// estimator, the heavy tail of the point-pair estimator on a shared edge and the finite
// variance of its control-variate form on a touching pair that may be blocked, shadows (exactly
// 0 when fully blocked, an analytic reference when partly blocked), a closed box with a
// floating cube (row sums, reciprocity, the energy identity through the driver),
// bit-for-bit determinism across thread counts, and the back-face statistics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "core/form_factor_math.h"
#include "core/geometry.h"
#include "core/random.h"
#include "formfactors/embree_scene.h"
#include "scene_builders.h"

namespace rad {
namespace {

constexpr double kParallel = 0.1998248957;       // unit squares facing at distance 1
constexpr double kPerpendicular = 0.2000437761;  // unit squares at a right angle, one shared edge

Scene sceneOf(std::vector<InputPolygon> polygons) {
    Scene scene;
    scene.name = "mc";
    scene.path = "mc.json";
    scene.surfaces.push_back({"grey", Rgb(0.5), Rgb(0.0)});
    scene.polygons = std::move(polygons);
    return scene;
}

// Emitter: the unit square at y = 0 facing +y. The others as named.
InputPolygon floorSquare() { return test::quad({0, 0, 0}, {0, 0, 1}, {1, 0, 0}, 0); }
InputPolygon ceilingSquare(double y) { return test::quad({0, y, 0}, {1, 0, 0}, {0, 0, 1}, 0); }  // faces -y
InputPolygon wallSquare() { return test::quad({0, 0, 0}, {0, 1, 0}, {0, 0, 1}, 0); }             // x = 0, faces +x

Mesh meshOf(const Scene& scene, const std::string& mesher = "none") {
    auto driver = test::makeDriver(scene, mesher, "exact", "direct");
    return driver->mesh();
}

std::unique_ptr<FormFactorKernel> makeKernel(const std::string& spec) {
    const auto choice = chooseKernel<FormFactorKernel>(spec, "test");
    return choice.entry->create(choice.params);
}

std::vector<double> rowOf(const FormFactorKernel& kernel, const Mesh& mesh, std::size_t i, std::uint64_t seed = 1) {
    RunContext context;
    context.seed = seed;
    std::vector<double> row(mesh.size(), 0.0);
    kernel.computeRow(i, row, context);
    return row;
}

// F_01 from element 0 to 1 with the given kernel spec, prepared on `mesh`, run seed `seed`.
double formFactor(const std::string& spec, const Mesh& mesh, std::uint64_t seed, std::size_t i = 0, std::size_t j = 1) {
    auto kernel = makeKernel(spec);
    kernel->prepare(mesh, RunContext{});
    return rowOf(*kernel, mesh, i, seed)[j];
}

struct Spread {
    double mean = 0, sd = 0;  // over the seeds: sd is the standard error of ONE estimate
};

Spread overSeeds(const std::string& spec, const Mesh& mesh, int seeds, std::size_t i = 0, std::size_t j = 1) {
    auto kernel = makeKernel(spec);
    kernel->prepare(mesh, RunContext{});
    std::vector<double> values;
    for (int s = 1; s <= seeds; ++s) values.push_back(rowOf(*kernel, mesh, i, std::uint64_t(s))[j]);
    Spread out;
    out.mean = std::accumulate(values.begin(), values.end(), 0.0) / values.size();
    double ss = 0;
    for (double v : values) ss += (v - out.mean) * (v - out.mean);
    out.sd = std::sqrt(ss / (values.size() - 1));
    return out;
}

double binomialError(double f, std::uint64_t n) { return std::sqrt(f * (1.0 - f) / double(n)); }

TEST(Random, FillGivesTheNumbersOfSingleDraws) {
    // Rng::fill runs four jumped LCG chains; it must be the same sequence, whatever the count
    // and wherever in the sequence it starts.
    for (std::size_t count : {0u, 1u, 3u, 4u, 5u, 16u, 63u, 64u, 67u}) {
        Rng one(7, 11, count), many(7, 11, count);
        for (int round = 0; round < 3; ++round) {
            std::vector<std::uint32_t> filled(count);
            many.fill(filled.data(), count);
            for (std::size_t k = 0; k < count; ++k) ASSERT_EQ(filled[k], one.nextUint()) << count << " " << k;
            ASSERT_EQ(many.nextUint(), one.nextUint()) << "state after fill(" << count << ")";
        }
    }
}

TEST(Random, BatchSamplerGivesThePointsOfSingleSamples) {
    // ElementSampler's batch form (vectorised for parallelograms, triangles and general
    // quads) against its one-point form, for every kind of element.
    const std::vector<std::vector<Vec3>> polygons = {
        {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}},                  // parallelogram
        {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}},                             // triangle
        {{0, 0, 0}, {2, 0, 0}, {1.7, 1.2, 0}, {0.1, 0.9, 0}},          // general quad
        {{0, 0, 0}, {1, 0, 0}, {1.3, 0.8, 0}, {0.5, 1.4, 0}, {-0.3, 0.7, 0}},  // pentagon
    };
    Rng rng(3, 5);
    std::vector<double> u1(37), u2(37), x(37), y(37), z(37);
    for (std::size_t k = 0; k < u1.size(); ++k) u1[k] = rng.uniform(), u2[k] = rng.uniform();
    u1[0] = 0.0, u2[0] = 0.0, u1[1] = std::nextafter(1.0, 0.0), u2[1] = std::nextafter(1.0, 0.0);
    for (const auto& polygon : polygons) {
        const ElementSampler sampler(polygon);
        sampler.sample(u1.data(), u2.data(), u1.size(), x.data(), y.data(), z.data());
        for (std::size_t k = 0; k < u1.size(); ++k) {
            const Vec3 p = sampler.sample(u1[k], u2[k]);
            EXPECT_NEAR(x[k], p.x, 1e-15) << polygon.size() << " " << k;
            EXPECT_NEAR(y[k], p.y, 1e-15) << polygon.size() << " " << k;
            EXPECT_NEAR(z[k], p.z, 1e-15) << polygon.size() << " " << k;
        }
    }
}

TEST(MonteCarloFormFactors, ExactValuesOfTheTestPairsAreRight) {
    EXPECT_NEAR(exactFormFactor(floorSquare().vertices, ceilingSquare(1).vertices), kParallel, 1e-9);
    EXPECT_NEAR(exactFormFactor(floorSquare().vertices, wallSquare().vertices), kPerpendicular, 1e-9);
}

TEST(MonteCarloFormFactors, RegisteredWithCheckedParameters) {
    const auto choice = chooseKernel<FormFactorKernel>("montecarlo", "test");
    EXPECT_EQ(choice.params.word("strategy"), "hemisphere");
    EXPECT_EQ(choice.params.integer("samples"), 256);
    EXPECT_EQ(choice.params.integer("seed"), 0);
    EXPECT_TRUE(choice.entry->create(choice.params)->accountsForOcclusion());
    EXPECT_THROW(chooseKernel<FormFactorKernel>("montecarlo:samples=0", "test"), UserError);
    EXPECT_THROW(chooseKernel<FormFactorKernel>("montecarlo:strategy=hemicube", "test"), UserError);
}

TEST(MonteCarloFormFactors, HemisphereWithinFourStandardErrors) {
    const std::uint64_t n = 20000;
    const std::string spec = "montecarlo:strategy=hemisphere,samples=" + std::to_string(n);
    for (const auto& [other, exact] : {std::pair{ceilingSquare(1), kParallel}, std::pair{wallSquare(), kPerpendicular}}) {
        const Mesh mesh = meshOf(sceneOf({floorSquare(), other}));
        const double f = formFactor(spec, mesh, 7);
        std::printf("hemisphere N=%llu: F=%.5f exact %.5f (%.2f standard errors)\n", (unsigned long long)n, f, exact,
                    (f - exact) / binomialError(exact, n));
        EXPECT_NEAR(f, exact, 4.0 * binomialError(exact, n)) << "exact " << exact;
        // And the other way round (both squares have area 1: F_10 = F_01).
        EXPECT_NEAR(formFactor(spec, mesh, 7, 1, 0), exact, 4.0 * binomialError(exact, n));
    }
}

TEST(MonteCarloFormFactors, HemisphereSpreadFallsAsOneOverSqrtN) {
    const Mesh mesh = meshOf(sceneOf({floorSquare(), ceilingSquare(1)}));
    const Spread coarse = overSeeds("montecarlo:samples=256", mesh, 30);
    const Spread fine = overSeeds("montecarlo:samples=4096", mesh, 30);
    // Each spread is close to the binomial error, and their ratio is sqrt(4096 / 256) = 4;
    // with 30 seeds a sample standard deviation is good to about 13%.
    EXPECT_NEAR(coarse.sd, binomialError(kParallel, 256), 0.4 * binomialError(kParallel, 256));
    EXPECT_NEAR(fine.sd, binomialError(kParallel, 4096), 0.4 * binomialError(kParallel, 4096));
    const double ratio = coarse.sd / fine.sd;
    std::printf("spread over 30 seeds: N=256 %.5f, N=4096 %.5f, ratio %.2f (ideal 4)\n", coarse.sd, fine.sd, ratio);
    EXPECT_GT(ratio, 2.5);
    EXPECT_LT(ratio, 6.0);
    EXPECT_NEAR(fine.mean, kParallel, 4.0 * fine.sd / std::sqrt(30.0));
}

TEST(MonteCarloFormFactors, HemisphereUnbiasedAtASharedEdge) {
    // The origin offset off the surface must not bias rays that leave next to the edge.
    const Mesh mesh = meshOf(sceneOf({floorSquare(), wallSquare()}));
    const Spread s = overSeeds("montecarlo:samples=20000", mesh, 30);
    std::printf("shared edge, 30 seeds x 20000 rays: mean %.5f (exact %.5f), sd of the mean %.5f\n", s.mean,
                kPerpendicular, s.sd / std::sqrt(30.0));
    EXPECT_NEAR(s.mean, kPerpendicular, 4.0 * binomialError(kPerpendicular, 20000) / std::sqrt(30.0));
}

TEST(MonteCarloFormFactors, PairsCorrectOnTheOpposedPair) {
    const Mesh mesh = meshOf(sceneOf({floorSquare(), ceilingSquare(1)}));
    const Spread s = overSeeds("montecarlo:strategy=pairs,samples=4096", mesh, 16);
    ASSERT_GT(s.sd, 0.0);
    std::printf("pairs N=4096 over 16 seeds: mean %.5f sd %.5f (exact %.5f)\n", s.mean, s.sd, kParallel);
    EXPECT_NEAR(formFactor("montecarlo:strategy=pairs,samples=4096", mesh, 3), kParallel, 4.0 * s.sd);
    EXPECT_NEAR(s.mean, kParallel, 4.0 * s.sd / 4.0);  // mean of 16 estimates
    // Bounded weights (r >= 1): the error is small, well under the hemisphere's at equal N.
    EXPECT_LT(s.sd, binomialError(kParallel, 4096));
}

// One weight of the pairs estimator, w = A_j cos cos / (pi r^2) (A_j = 1 here), drawn with
// the kernel's own samplers. For batch sizes N = 1e2 .. 1e5, 21 independent batches each:
// the MEDIAN over batches of the sample variance and of max(w) / mean(w) (medians, since a
// heavy tail makes any single batch erratic).
struct TailStats {
    double variance, max_over_mean;
};
std::vector<TailStats> pairWeightStatistics(const InputPolygon& source, const InputPolygon& target) {
    const ElementSampler a(source.vertices), b(target.vertices);
    const Vec3 na = polygonUnitNormal(source.vertices), nb = polygonUnitNormal(target.vertices);
    std::vector<TailStats> out;
    for (std::uint64_t n = 100; n <= 100000; n *= 10) {
        std::vector<double> variances, ratios;
        for (std::uint64_t batch = 0; batch < 21; ++batch) {
            Rng rng(11, n, batch);
            double sum = 0, sum2 = 0, max = 0;
            for (std::uint64_t k = 0; k < n; ++k) {
                const Vec3 x = a.sample(rng.uniform(), rng.uniform()), y = b.sample(rng.uniform(), rng.uniform());
                const double w = pointPairKernel(x, na, y, nb);
                sum += w;
                sum2 += w * w;
                max = std::max(max, w);
            }
            const double mean = sum / double(n);
            variances.push_back((sum2 - double(n) * mean * mean) / double(n - 1));
            ratios.push_back(max / mean);
        }
        std::nth_element(variances.begin(), variances.begin() + 10, variances.end());
        std::nth_element(ratios.begin(), ratios.begin() + 10, ratios.end());
        out.push_back({variances[10], ratios[10]});
    }
    return out;
}

TEST(MonteCarloFormFactors, PairsHaveAHeavyTailOnASharedEdge) {
    const auto edge = pairWeightStatistics(floorSquare(), wallSquare());
    const auto opposed = pairWeightStatistics(floorSquare(), ceilingSquare(1));
    ASSERT_EQ(edge.size(), 4u);
    for (std::size_t k = 0; k < edge.size(); ++k)
        std::printf("N=1e%zu (medians of 21 batches)  shared edge: var %.4g max/mean %.4g   opposed: var %.4g max/mean %.4g\n",
                    k + 2, edge[k].variance, edge[k].max_over_mean, opposed[k].variance, opposed[k].max_over_mean);
    // Opposed: bounded weights (r >= 1); the sample variance settles and max/mean stays
    // below its bound 1 / (pi F).
    for (const TailStats& s : opposed) {
        EXPECT_NEAR(s.variance, opposed.back().variance, 0.1 * opposed.back().variance);
        EXPECT_LT(s.max_over_mean, 1.0 / (std::acos(-1.0) * 0.19));
    }
    // Shared edge: w grows like 1/r^2 at the edge, P(w > W) ~ W^(-3/2): infinite variance.
    // The typical sample variance grows like N^(1/3) instead of settling (x10 over 1e2..1e5),
    // and the largest weight like N^(2/3) against the mean (x100).
    EXPECT_GT(edge.back().variance, 4.0 * edge.front().variance);
    EXPECT_GT(edge.back().max_over_mean, 30.0 * edge.front().max_over_mean);
    for (std::size_t k = 1; k < edge.size(); ++k) EXPECT_GT(edge[k].variance, edge[k - 1].variance);
}

// So the kernel does not estimate such a pair when nothing can come between the two: the floor
// and the wall alone share an edge and no third polygon exists, so F is the exact one, on any seed
// and in both directions, and no point pair is drawn for it.
TEST(MonteCarloFormFactors, PairsTakeTheExactFormFactorOfTouchingPairsNothingCanBlock) {
    const Mesh mesh = meshOf(sceneOf({floorSquare(), wallSquare()}));
    ASSERT_EQ(mesh.size(), 2u);
    auto kernel = makeKernel("montecarlo:strategy=pairs,samples=16");
    kernel->prepare(mesh, RunContext{});
    for (std::uint64_t seed : {1u, 2u}) {
        EXPECT_EQ(rowOf(*kernel, mesh, 0, seed)[1], exactFormFactor(mesh.polygon(0), mesh.polygon(1)));
        EXPECT_EQ(rowOf(*kernel, mesh, 1, seed)[0], exactFormFactor(mesh.polygon(1), mesh.polygon(0)));
    }
    const auto stats = kernel->statistics();
    EXPECT_EQ(stats["exact_touching_pairs"].get<std::uint64_t>(), 4u);  // two rows on two seeds
    EXPECT_EQ(stats["point_pairs"].get<std::uint64_t>(), 0u);
    EXPECT_NEAR(exactFormFactor(mesh.polygon(0), mesh.polygon(1)), kPerpendicular, 1e-9);
}

// The floor and the wall share an edge, and a plate at y = 0.3 over x in [0.2, 0.5], z in
// [0.3, 0.7] (facing down) stands between them: the pair MAY be blocked, so its F is
// estimated, and the plate really blocks some point pairs (those from x >= 0.2 to y >= 0.3,
// all at r >= 0.36 from each other: none near the shared edge).
Scene touchingPairBehindAPlate() {
    return sceneOf({floorSquare(), wallSquare(), test::quad({0.2, 0.3, 0.3}, {0.3, 0, 0}, {0, 0, 0.4}, 0)});
}

// The estimate of such a pair has a finite variance: its spread over seeds falls as
// 1/sqrt(N), a ratio of 2 from N to 4N, and its mean is the hemisphere estimator's (binomial,
// unbiased; HemisphereUnbiasedAtASharedEdge). Measured over the same 200 seeds with the
// plain point-pair estimator (before the control variate, whose spreads were 0.00147 ->
// 0.00068 and 0.00142 -> 0.00071): floor -> wall sd 0.0632 at N = 1024 and 0.0204 at 4096
// (ratio 3.10), wall -> floor 0.0278 and 0.0250 (ratio 1.11): no 1/sqrt(N) law.
TEST(MonteCarloFormFactors, PairsHaveAFiniteVarianceOnATouchingPairThatMayBeBlocked) {
    const Mesh mesh = meshOf(touchingPairBehindAPlate());
    ASSERT_EQ(mesh.size(), 3u);
    const std::uint64_t rays = 400000;
    for (const auto& [i, j] : {std::pair<std::size_t, std::size_t>{0, 1}, {1, 0}}) {
        const double reference = formFactor("montecarlo:samples=" + std::to_string(rays), mesh, 3, i, j);
        const double reference_error = binomialError(reference, rays);
        const Spread coarse = overSeeds("montecarlo:strategy=pairs,samples=1024", mesh, 200, i, j);
        const Spread fine = overSeeds("montecarlo:strategy=pairs,samples=4096", mesh, 200, i, j);
        const double ratio = coarse.sd / fine.sd;
        std::printf("touching pair %zu -> %zu behind a plate: hemisphere %.5f (se %.5f); pairs over 200 seeds: N=1024 "
                    "mean %.5f sd %.5f, N=4096 mean %.5f sd %.5f, ratio %.2f (ideal 2)\n",
                    i, j, reference, reference_error, coarse.mean, coarse.sd, fine.mean, fine.sd, ratio);
        // The plate takes a sizeable part of the unoccluded F away.
        EXPECT_LT(reference, kPerpendicular - 0.01);
        // With 200 seeds a sample standard deviation is good to about 5%, the ratio to about 7%.
        EXPECT_GT(ratio, 1.6);
        EXPECT_LT(ratio, 2.5);
        // And 20 times below the plain estimator's spread at N = 4096 (0.020 and 0.025).
        EXPECT_LT(fine.sd, 0.001);
        EXPECT_NEAR(fine.mean, reference, 4.0 * std::sqrt(fine.sd * fine.sd / 200.0 + reference_error * reference_error));
    }
    // The pair was estimated with shadow rays, and the plate blocked some of them.
    auto kernel = makeKernel("montecarlo:strategy=pairs,samples=1024");
    kernel->prepare(mesh, RunContext{});
    rowOf(*kernel, mesh, 0);
    const auto stats = kernel->statistics();
    EXPECT_EQ(stats["exact_touching_pairs"].get<std::uint64_t>(), 0u);
    EXPECT_GT(stats["shadow_rays"].get<double>(), 0.0);
    EXPECT_GT(stats["blocked_fraction"].get<double>(), 0.01);
}

// Emitter (y = 0, up), a blocker at y = 0.5 facing down, receiver at y = 1 facing down.
Scene shadowPlates(double lo, double hi) {
    return sceneOf({floorSquare(), test::quad({lo, 0.5, lo}, {hi - lo, 0, 0}, {0, 0, hi - lo}, 0), ceilingSquare(1)});
}

InputPolygon rectangleAt(double y, double x0, double x1, double z0, double z1) {  // facing -y
    return test::quad({x0, y, z0}, {x1 - x0, 0, 0}, {0, 0, z1 - z0}, 0);
}

// F(emitter -> receiver) with the blocker [0.25, 0.75]^2 at y = 0.5, by the midpoint rule
// over the emitter of Lambert's point-to-polygon form factor of the visible part: from
// (px, 0, pz) the blocker's shadow on y = 1 is [0.5 - px, 1.5 - px] x [0.5 - pz, 1.5 - pz].
double partlyBlockedReference() {
    const int m = 200;
    const auto receiver = ceilingSquare(1).vertices;
    double sum = 0;
    for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b) {
            const double px = (a + 0.5) / m, pz = (b + 0.5) / m;
            const Vec3 p(px, 0, pz), n(0, 1, 0);
            double f = pointToPolygonFormFactor(p, n, receiver);
            const double x0 = std::max(0.0, 0.5 - px), x1 = std::min(1.0, 1.5 - px);
            const double z0 = std::max(0.0, 0.5 - pz), z1 = std::min(1.0, 1.5 - pz);
            if (x1 > x0 && z1 > z0) f -= pointToPolygonFormFactor(p, n, rectangleAt(1, x0, x1, z0, z1).vertices);
            sum += f;
        }
    return sum / (double(m) * m);
}

TEST(MonteCarloFormFactors, FullyBlockedPairIsExactlyZero) {
    const Mesh mesh = meshOf(shadowPlates(-0.5, 1.5));
    for (const char* spec : {"montecarlo:strategy=hemisphere,samples=20000", "montecarlo:strategy=pairs,samples=2000"}) {
        auto kernel = makeKernel(spec);
        kernel->prepare(mesh, RunContext{});
        const auto row = rowOf(*kernel, mesh, 0);
        EXPECT_EQ(row[2], 0.0) << spec;  // emitter -> receiver
        EXPECT_GT(row[1], 0.3) << spec;  // emitter -> blocker
        EXPECT_EQ(rowOf(*kernel, mesh, 2)[0], 0.0) << spec;  // receiver -> emitter
    }
}

TEST(MonteCarloFormFactors, PartlyBlockedPairMatchesReference) {
    const double reference = partlyBlockedReference();
    // The blocker's own shadow takes a sizeable part away from the unoccluded value.
    EXPECT_LT(reference, kParallel - 0.05);
    EXPECT_GT(reference, 0.05);
    const Mesh mesh = meshOf(shadowPlates(0.25, 0.75));
    const std::uint64_t n = 100000;
    const double hemisphere = formFactor("montecarlo:samples=" + std::to_string(n), mesh, 5, 0, 2);
    EXPECT_NEAR(hemisphere, reference, 4.0 * binomialError(reference, n));
    const Spread pairs = overSeeds("montecarlo:strategy=pairs,samples=20000", mesh, 10, 0, 2);
    std::printf("partly blocked: reference %.5f, hemisphere %.5f (se %.5f), pairs mean %.5f (sd of one %.5f)\n", reference,
                hemisphere, binomialError(reference, n), pairs.mean, pairs.sd);
    EXPECT_NEAR(pairs.mean, reference, 4.0 * pairs.sd / std::sqrt(10.0));
    EXPECT_NEAR(formFactor("montecarlo:strategy=pairs,samples=20000", mesh, 99, 0, 2), reference, 4.0 * pairs.sd);
    // Shadow rays were traced (the blocker lies between the two) and some were blocked.
    auto kernel = makeKernel("montecarlo:strategy=pairs,samples=1000");
    kernel->prepare(mesh, RunContext{});
    rowOf(*kernel, mesh, 0);
    const auto stats = kernel->statistics();
    EXPECT_GT(stats["shadow_rays"].get<double>(), 0.0);
    EXPECT_GT(stats["blocked_fraction"].get<double>(), 0.05);
}

// boxRoom (inward faces, floor emits) with a floating cube of 6 outward-facing quads.
Scene boxWithCube(double rho) {
    Scene scene = test::boxRoom(rho, 1.0, 0.0);
    scene.surfaces.push_back({"cube", Rgb(rho), Rgb(0.0)});
    const int s = int(scene.surfaces.size()) - 1;
    const Vec3 o(0.35, 0.3, 0.35);
    const double e = 0.3;
    const Vec3 X(e, 0, 0), Y(0, e, 0), Z(0, 0, e);
    scene.polygons.push_back(test::quad(o, X, Z, s));          // bottom, faces -y
    scene.polygons.push_back(test::quad(o + Y, Z, X, s));      // top, +y
    scene.polygons.push_back(test::quad(o, Z, Y, s));          // x0, -x
    scene.polygons.push_back(test::quad(o + X, Y, Z, s));      // x1, +x
    scene.polygons.push_back(test::quad(o, Y, X, s));          // z0, -z
    scene.polygons.push_back(test::quad(o + Z, X, Y, s));      // z1, +z
    return scene;
}

TEST(MonteCarloFormFactors, ClosedBoxHemisphereRowsReciprocityAndEnergy) {
    const double rho = 0.5;
    const std::uint64_t n = 4096;
    auto driver = test::makeDriver(boxWithCube(rho), "uniform:max_edge=0.25", "montecarlo:samples=" + std::to_string(n),
                                   "direct");
    const Mesh& mesh = driver->mesh();
    ASSERT_EQ(mesh.size(), 6u * 16u + 6u * 4u);
    for (std::size_t k = 96; k < mesh.size(); ++k) ASSERT_GT(glm::length(mesh.elements[k].centroid - Vec3(0.5)), 0.1);
    driver->solve();
    FormFactorMatrix& f = driver->formFactors();
    const std::size_t size = mesh.size();

    // Rows: every ray hits a front side, so each row is a count that sums to exactly 1.
    const auto stats = f.kernel().statistics();
    EXPECT_EQ(stats["back_face_fraction"].get<double>(), 0.0);
    EXPECT_EQ(stats["escaped_fraction"].get<double>(), 0.0);
    EXPECT_EQ(stats["rays"].get<std::uint64_t>(), size * n);
    for (std::size_t i = 0; i < size; ++i) {
        const auto row = f.row(i);
        EXPECT_NEAR(std::accumulate(row.begin(), row.end(), 0.0), 1.0, 1e-12) << "row " << i;
    }

    // Reciprocity A_i F_ij = A_j F_ji, each side binomial: z-scores with the pooled value.
    double z2 = 0, zmax = 0;
    std::size_t pairs = 0;
    for (std::size_t i = 0; i < size; ++i)
        for (std::size_t j = i + 1; j < size; ++j) {
            const double ai = mesh.elements[i].area, aj = mesh.elements[j].area;
            const double gi = ai * f.at(i, j), gj = aj * f.at(j, i), g = 0.5 * (gi + gj);
            if (g * n / std::max(ai, aj) < 20) continue;  // too few hits for a normal approximation
            const double pi = g / ai, pj = g / aj;
            const double sigma = std::sqrt(ai * ai * pi * (1 - pi) / n + aj * aj * pj * (1 - pj) / n);
            const double z = (gi - gj) / sigma;
            z2 += z * z;
            zmax = std::max(zmax, std::abs(z));
            ++pairs;
        }
    ASSERT_GT(pairs, 1000u);
    std::printf("reciprocity: %zu pairs, mean z^2 %.3f, max |z| %.2f\n", pairs, z2 / pairs, zmax);
    EXPECT_NEAR(z2 / pairs, 1.0, 0.15) << pairs << " pairs";
    EXPECT_LT(zmax, 5.5);

    // Energy: S = sum A B, S_E = sum A E. Exactly S - S_E / (1 - rho) = rho / (1 - rho)
    // (c - A).B with c_j = sum_i A_i F_ij, whose expectation is A_j: so within
    // 4 sigma, sigma^2 = (rho / (1 - rho))^2 sum_i A_i^2 Var(sum_j F_ij B_j) (multinomial rows).
    const auto& b = driver->latest()->radiosity;
    double s = 0, se = 0, deviation = 0, variance = 0;
    std::vector<double> c(size, 0.0);
    for (std::size_t i = 0; i < size; ++i) {
        const double ai = mesh.elements[i].area;
        s += ai * b[i].r;
        se += ai * mesh.elements[i].emission.r;
        double m1 = 0, m2 = 0;
        for (std::size_t j = 0; j < size; ++j) {
            c[j] += ai * f.at(i, j);
            m1 += f.at(i, j) * b[j].r;
            m2 += f.at(i, j) * b[j].r * b[j].r;
        }
        variance += ai * ai * (m2 - m1 * m1) / double(n);
    }
    for (std::size_t j = 0; j < size; ++j) deviation += (c[j] - mesh.elements[j].area) * b[j].r;
    const double k = rho / (1 - rho);
    std::printf("energy: sum A B %.6f, sum A E / (1 - rho) %.6f, sigma %.2g\n", s, se / (1 - rho), k * std::sqrt(variance));
    EXPECT_NEAR(s - se / (1 - rho), k * deviation, 1e-9 * s);  // the solver solved our F
    EXPECT_NEAR(s, se / (1 - rho), 4.0 * k * std::sqrt(variance) + 1e-12) << "sigma " << k * std::sqrt(variance);
}

TEST(MonteCarloFormFactors, ClosedBoxPairsRowsAndReciprocity) {
    // A coarse mesh (30 elements), 8 seeds: per pair a mean and a standard error.
    const Mesh mesh = meshOf(boxWithCube(0.5), "uniform:max_edge=0.5");
    ASSERT_EQ(mesh.size(), 30u);
    const std::size_t size = mesh.size();
    const int seeds = 8;
    auto kernel = makeKernel("montecarlo:strategy=pairs,samples=2048");
    kernel->prepare(mesh, RunContext{});
    std::vector<std::vector<std::vector<double>>> f(seeds);  // [seed][i][j]
    for (int s = 0; s < seeds; ++s)
        for (std::size_t i = 0; i < size; ++i) f[s].push_back(rowOf(*kernel, mesh, i, std::uint64_t(s + 1)));
    // Rays were needed (the cube stands between walls), and the cube blocked some of them.
    const auto stats = kernel->statistics();
    EXPECT_GT(stats["shadow_rays"].get<double>(), 0.0);
    EXPECT_GT(stats["blocked_fraction"].get<double>(), 0.01);

    // Row sums: every row has neighbours across a shared edge, some of which the cube might
    // block; their F is the exact unoccluded one minus the part found blocked (a control
    // variate of finite variance, not the plain estimator, whose infinite variance let a rare
    // huge weight throw a row sum far off). Measured: median of row sum - 1 -0.0003, 80%
    // within 0.0036, worst 0.0136; with the plain estimator on touching pairs -0.0068,
    // 0.0364 and 0.74.
    std::vector<double> deviations;
    for (int s = 0; s < seeds; ++s)
        for (std::size_t i = 0; i < size; ++i)
            deviations.push_back(std::accumulate(f[s][i].begin(), f[s][i].end(), 0.0) - 1.0);
    std::sort(deviations.begin(), deviations.end());
    const double median = deviations[deviations.size() / 2];
    std::vector<double> absolute(deviations);
    for (double& d : absolute) d = std::abs(d);
    std::sort(absolute.begin(), absolute.end());
    const double p80 = absolute[absolute.size() * 8 / 10];
    std::printf("pairs in the box: row sum - 1: median %.4f, 80%% within %.4f, worst %.3g\n", median, p80, absolute.back());
    EXPECT_NEAR(median, 0.0, 0.02);
    EXPECT_LT(p80, 0.05);
    EXPECT_LT(absolute.back(), 0.05);  // no row thrown off by one weight

    // Reciprocity on pairs that share no point (finite variance): z-scores of
    // A_i F_ij - A_j F_ji from the means and spreads over the seeds.
    auto touching = [&](std::size_t i, std::size_t j) {
        for (const Vec3& p : mesh.polygon(i))
            for (const Vec3& q : mesh.polygon(j))
                if (glm::length(p - q) < 1e-9) return true;
        return false;
    };
    double z2 = 0, zmax = 0;
    std::size_t pairs = 0;
    for (std::size_t i = 0; i < size; ++i)
        for (std::size_t j = i + 1; j < size; ++j) {
            if (touching(i, j)) continue;
            double mi = 0, mj = 0, vi = 0, vj = 0;
            for (int s = 0; s < seeds; ++s) {
                mi += mesh.elements[i].area * f[s][i][j] / seeds;
                mj += mesh.elements[j].area * f[s][j][i] / seeds;
            }
            for (int s = 0; s < seeds; ++s) {
                vi += std::pow(mesh.elements[i].area * f[s][i][j] - mi, 2) / (seeds - 1);
                vj += std::pow(mesh.elements[j].area * f[s][j][i] - mj, 2) / (seeds - 1);
            }
            if (mi + mj == 0.0) continue;  // facing away or fully hidden: both exactly 0
            ASSERT_GT(vi + vj, 0.0) << i << " " << j;
            const double z = (mi - mj) / std::sqrt((vi + vj) / seeds);
            z2 += z * z;
            zmax = std::max(zmax, std::abs(z));
            ++pairs;
        }
    std::printf("pairs reciprocity on %zu non-touching pairs: mean z^2 %.3f, max |z| %.2f\n", pairs, z2 / pairs, zmax);
    ASSERT_GT(pairs, 100u);
    // With spreads estimated from 8 seeds z follows roughly Student's t (7 degrees of
    // freedom: E z^2 = 7/5, P(|t| > 5.4) = 0.001).
    EXPECT_NEAR(z2 / pairs, 1.4, 0.4);
    EXPECT_LT(zmax, 6.0);
}

TEST(MonteCarloFormFactors, SameSeedSameNumbersWhateverTheThreadCount) {
    for (const char* spec : {"montecarlo:samples=512", "montecarlo:strategy=pairs,samples=32"}) {
        std::vector<std::vector<double>> rows[2];
        std::vector<Rgb> radiosity[2];
        for (int t = 0; t < 2; ++t) {
            DriverOptions options;
            options.threads = t + 1;
            options.seed = 42;
            auto driver = test::makeDriver(boxWithCube(0.5), "uniform:max_edge=0.25", spec, "direct", options);
            driver->solve();
            for (std::size_t i = 0; i < driver->mesh().size(); ++i) {
                const auto row = driver->formFactors().row(i);
                rows[t].emplace_back(row.begin(), row.end());
            }
            radiosity[t] = driver->latest()->radiosity;
        }
        ASSERT_EQ(rows[0].size(), rows[1].size());
        for (std::size_t i = 0; i < rows[0].size(); ++i)
            ASSERT_EQ(std::memcmp(rows[0][i].data(), rows[1][i].data(), rows[0][i].size() * sizeof(double)), 0)
                << spec << " row " << i;
        for (std::size_t i = 0; i < radiosity[0].size(); ++i) ASSERT_EQ(radiosity[0][i], radiosity[1][i]) << spec;
    }
}

TEST(MonteCarloFormFactors, SeedParameterOverridesTheRunSeed) {
    const Mesh mesh = meshOf(sceneOf({floorSquare(), ceilingSquare(1)}));
    EXPECT_NE(formFactor("montecarlo", mesh, 1), formFactor("montecarlo", mesh, 2));
    EXPECT_EQ(formFactor("montecarlo:seed=9", mesh, 1), formFactor("montecarlo:seed=9", mesh, 2));
    EXPECT_EQ(formFactor("montecarlo:seed=9", mesh, 77), formFactor("montecarlo", mesh, 9));
}

TEST(MonteCarloFormFactors, BackFacesAbsorbAndAreCounted) {
    // The receiver at y = 1 faces up: the emitter sees only its back.
    const Mesh mesh = meshOf(sceneOf({floorSquare(), test::quad({0, 1, 0}, {0, 0, 1}, {1, 0, 0}, 0)}));
    const std::uint64_t n = 20000;
    auto kernel = makeKernel("montecarlo:samples=" + std::to_string(n));
    kernel->prepare(mesh, RunContext{});
    const auto row = rowOf(*kernel, mesh, 0);
    EXPECT_EQ(row[1], 0.0);
    const auto stats = kernel->statistics();
    // The emitter's rays that reach the square hit its back: a fraction F = 0.19982...
    EXPECT_NEAR(stats["back_face_fraction"].get<double>(), kParallel, 4.0 * binomialError(kParallel, n));
    EXPECT_NEAR(stats["escaped_fraction"].get<double>(), 1.0 - kParallel, 4.0 * binomialError(kParallel, n));
    // Pairs never exchange energy with a back side either.
    auto pairs = makeKernel("montecarlo:strategy=pairs,samples=100");
    pairs->prepare(mesh, RunContext{});
    EXPECT_EQ(rowOf(*pairs, mesh, 0)[1], 0.0);
}

TEST(MonteCarloFormFactors, Cancels) {
    const Mesh mesh = meshOf(sceneOf({floorSquare(), ceilingSquare(1)}));
    for (const char* spec : {"montecarlo:samples=100000", "montecarlo:strategy=pairs,samples=1000"}) {
        auto kernel = makeKernel(spec);
        kernel->prepare(mesh, RunContext{});
        RunContext context;
        context.cancel.cancel();
        std::vector<double> row(mesh.size(), 0.0);
        EXPECT_THROW(kernel->computeRow(0, row, context), Cancelled) << spec;
    }
}

}  // namespace
}  // namespace rad
