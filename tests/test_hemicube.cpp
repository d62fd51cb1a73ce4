// Tests of the hemicube form-factor kernel (kernels/formfactors/hemicube.cpp).
//
// References, independent of the code under test:
//  * Lambert's point-to-polygon formula (core/form_factor_math.h) at the source centroid:
//    what a hemicube converges to as its resolution rises (the proximity assumption);
//  * the exact area-to-area value for opposed unit squares at distance 1 (Howell C-11),
//    approached by a finely meshed pair;
//  * closed scenes, where every row sums to 1 and reciprocity gives the energy identity;
//  * shadow geometries built so that the visible part of the emitter from the receiver's
//    centroid is a known polygon.
#include "formfactors/hemicube.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

#include "core/form_factor_math.h"
#include "scene_builders.h"

namespace rad {
namespace {

using Poly = std::vector<Vec3>;
constexpr double kOpposedExact = 0.1998248957;   // Howell C-11, unit squares at distance 1
constexpr double kOpposedPoint = 0.2394564705;   // from the source's centre

Scene sceneOf(const std::vector<Poly>& polygons, double rho = 0.5, double emission = 0.0) {
    Scene scene;
    scene.name = "test";
    scene.path = "test.json";
    for (std::size_t k = 0; k < polygons.size(); ++k) {
        scene.surfaces.push_back({"s" + std::to_string(k), Rgb(rho), Rgb(k == 0 ? emission : 0.0)});
        InputPolygon p;
        p.vertices = polygons[k];
        p.surface = int(k);
        p.where = {"test", 0};
        scene.polygons.push_back(p);
    }
    return scene;
}

Mesh meshOf(const Scene& scene, const std::string& mesher) {
    auto driver = test::makeDriver(scene, mesher, "exact", "direct");
    return driver->mesh();
}

std::vector<double> rowOf(const HemicubeFormFactors& kernel, const Mesh& mesh, std::size_t i) {
    std::vector<double> row(mesh.size(), 0.0);
    kernel.computeRow(i, row, RunContext{});
    return row;
}

// Unit source square at z = 0 facing +z, and a unit square at z = 1 facing -z.
Poly sourceSquare() { return test::quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0).vertices; }
Poly opposedSquare() { return test::quad({0, 0, 1}, {0, 1, 0}, {1, 0, 0}, 0).vertices; }

// F from element 0's centroid to element 1 at several resolutions.
std::vector<double> convergence(const Poly& source, const Poly& target, const std::vector<int>& resolutions,
                                double reference) {
    const Mesh mesh = meshOf(sceneOf({source, target}), "none");
    std::vector<double> errors;
    for (int n : resolutions) {
        HemicubeFormFactors kernel(n);
        kernel.prepare(mesh, RunContext{});
        const double f = rowOf(kernel, mesh, 0)[1];
        errors.push_back(std::abs(f - reference));
        std::printf("    N = %4d  F = %.10f  reference %.10f  error %.2e\n", n, f, reference, f - reference);
    }
    return errors;
}

TEST(HemicubeConvergence, OpposedSquaresGiveThePointValueAtTheCentroid) {
    const Poly target = opposedSquare();
    const double reference = pointToPolygonFormFactor({0.5, 0.5, 0.0}, {0, 0, 1}, target);
    EXPECT_NEAR(reference, kOpposedPoint, 1e-9);
    // The square's edges fall on pixel edges when N is a multiple of 4: exact up to float.
    const auto errors = convergence(sourceSquare(), target, {64, 128, 256, 512}, reference);
    for (double e : errors) EXPECT_LT(e, 1e-6);
    // +19.8% against the area-to-area value: the proximity assumption.
    EXPECT_NEAR(kOpposedPoint / kOpposedExact - 1.0, 0.198, 1e-3);
}

TEST(HemicubeConvergence, RotatedOpposedSquareErrorFallsWithResolution) {
    // The target turned by 30 degrees about the axis and shifted: no edge on a pixel line.
    Poly target = opposedSquare();
    const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
    for (Vec3& p : target) {
        const Vec3 q = p - Vec3(0.5, 0.5, 0.0);
        p = Vec3(0.5 + 0.13 + c * q.x - s * q.y, 0.5 - 0.07 + s * q.x + c * q.y, p.z);
    }
    const double reference = pointToPolygonFormFactor({0.5, 0.5, 0.0}, {0, 0, 1}, target);
    const auto errors = convergence(sourceSquare(), target, {64, 128, 256, 512}, reference);
    EXPECT_LT(errors[0], 2e-3);
    EXPECT_LT(errors[3], 2e-4);
    EXPECT_LT(errors[3], errors[0]);
    EXPECT_LT(errors[2] + errors[3], errors[0] + errors[1]);
}

TEST(HemicubeConvergence, PerpendicularSquaresSharingAnEdge) {
    // Wall x = 0 facing +x, over the floor square; seen across the top and a side face.
    const Poly wall = test::quad({0, 0, 0}, {0, 1, 0}, {0, 0, 1}, 0).vertices;
    const double reference = pointToPolygonFormFactor({0.5, 0.5, 0.0}, {0, 0, 1}, wall);
    const auto errors = convergence(sourceSquare(), wall, {64, 128, 256, 512}, reference);
    EXPECT_LT(errors[0], 2e-3);
    EXPECT_LT(errors[3], 3e-4);
    EXPECT_LT(errors[3], errors[0]);
}

// Area-averaged F between the opposed squares, each meshed uniformly.
double meshedOpposed(double max_edge, int resolution) {
    const Mesh mesh = meshOf(sceneOf({sourceSquare(), opposedSquare()}), "uniform:max_edge=" + test::num(max_edge));
    HemicubeFormFactors kernel(resolution);
    kernel.prepare(mesh, RunContext{});
    double area = 0.0, sum = 0.0;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        if (mesh.elements[i].polygon != 0) continue;
        const auto row = rowOf(kernel, mesh, i);
        double to_target = 0.0;
        for (std::size_t j = 0; j < mesh.size(); ++j)
            if (mesh.elements[j].polygon == 1) to_target += row[j];
        sum += mesh.elements[i].area * to_target;
        area += mesh.elements[i].area;
    }
    return sum / area;
}

TEST(HemicubeMeshed, FinelyMeshedOpposedSquaresApproachTheExactValue) {
    const double f4 = meshedOpposed(0.25, 128), f8 = meshedOpposed(0.125, 128), f16 = meshedOpposed(1.0 / 16, 256);
    std::printf("    4x4 %.6f  8x8 %.6f  16x16 %.6f  exact %.10f\n", f4, f8, f16, kOpposedExact);
    EXPECT_NEAR(f8, kOpposedExact, 0.02 * kOpposedExact);
    EXPECT_NEAR(f16, kOpposedExact, 0.005 * kOpposedExact);
    EXPECT_LT(std::abs(f16 - kOpposedExact), std::abs(f8 - kOpposedExact));
    EXPECT_LT(std::abs(f8 - kOpposedExact), std::abs(f4 - kOpposedExact));
}

TEST(HemicubeClosed, CubeRowsSumToOne) {
    const Mesh mesh = meshOf(test::boxRoom(0.5, 1.0, 0.0), "uniform:max_edge=0.25");
    ASSERT_EQ(mesh.size(), 96u);
    HemicubeFormFactors kernel(128);
    kernel.prepare(mesh, RunContext{});
    double worst = 0.0;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const auto row = rowOf(kernel, mesh, i);
        worst = std::max(worst, std::abs(std::accumulate(row.begin(), row.end(), 0.0) - 1.0));
        for (std::size_t j = 0; j < row.size(); ++j) {
            EXPECT_GE(row[j], 0.0);
            if (mesh.elements[j].polygon == mesh.elements[i].polygon) {
                EXPECT_EQ(row[j], 0.0);
            }
        }
    }
    std::printf("    worst |row sum - 1| = %.3e\n", worst);
    EXPECT_LT(worst, 1e-3);
}

// Shadow plates: emitter (z = 0, facing +z), a blocker at z = 0.5, receiver (z = 1, facing -z).
Poly rectangle(double x0, double x1, double y0, double y1, double z, bool up) {
    return up ? Poly{{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}}
              : Poly{{x0, y0, z}, {x0, y1, z}, {x1, y1, z}, {x1, y0, z}};
}

TEST(HemicubeShadows, FullyBlockedPairGivesZero) {
    for (bool blocker_up : {true, false}) {
        const Mesh mesh = meshOf(sceneOf({rectangle(0, 1, 0, 1, 0, true), rectangle(-2, 3, -2, 3, 0.5, blocker_up),
                                          rectangle(0, 1, 0, 1, 1, false)}),
                                 "none");
        HemicubeFormFactors kernel(256);
        kernel.prepare(mesh, RunContext{});
        const auto from_emitter = rowOf(kernel, mesh, 0), from_receiver = rowOf(kernel, mesh, 2);
        EXPECT_EQ(from_emitter[2], 0.0) << "blocker facing " << (blocker_up ? "+z" : "-z");
        EXPECT_EQ(from_receiver[0], 0.0) << "blocker facing " << (blocker_up ? "+z" : "-z");
        // The blocker takes what it hides when its front faces the viewer, nothing otherwise.
        EXPECT_GT(from_emitter[1] + from_receiver[1], 0.3);
        EXPECT_EQ(blocker_up ? from_emitter[1] : from_receiver[1], 0.0);
    }
}

TEST(HemicubeShadows, PartlyBlockedPairMatchesTheVisiblePart) {
    // The blocker covers x <= 0.6 at z = 0.5; from the receiver's centre (0.5, 0.5, 1) its
    // edge projects to x = 0.7 on the emitter, whose visible part is [0.7, 1] x [0, 1].
    const Poly emitter = rectangle(0, 1, 0, 1, 0, true), receiver = rectangle(0, 1, 0, 1, 1, false);
    const Mesh mesh = meshOf(sceneOf({emitter, rectangle(-2, 0.6, -2, 3, 0.5, false), receiver}), "none");
    const double reference = pointToPolygonFormFactor({0.5, 0.5, 1.0}, {0, 0, -1}, rectangle(0.7, 1, 0, 1, 0, true));
    std::vector<double> errors;
    for (int n : {128, 512}) {
        HemicubeFormFactors kernel(n);
        kernel.prepare(mesh, RunContext{});
        const double f = rowOf(kernel, mesh, 2)[0];
        std::printf("    N = %d  F = %.8f  visible-part reference %.8f\n", n, f, reference);
        errors.push_back(std::abs(f - reference));
    }
    EXPECT_LT(errors[0], 2e-3);
    EXPECT_LT(errors[1], 5e-4);
    EXPECT_GT(reference, 0.02);
}

// A closed unit box (floor emits) with a cube of six outward quads floating inside.
Scene boxWithBlock(double rho) {
    Scene scene = test::boxRoom(rho, 1.0, 0.0);
    scene.surfaces.push_back({"block", Rgb(rho), Rgb(0.0)});
    const int s = int(scene.surfaces.size()) - 1;
    const double a = 0.35, w = 0.3;
    const Vec3 X(w, 0, 0), Y(0, w, 0), Z(0, 0, w);
    scene.polygons.push_back(test::quad({a, a, a}, X, Z, s));          // y = a, facing -y
    scene.polygons.push_back(test::quad({a, a + w, a}, Z, X, s));      // y = a + w, +y
    scene.polygons.push_back(test::quad({a, a, a}, Z, Y, s));          // x = a, -x
    scene.polygons.push_back(test::quad({a + w, a, a}, Y, Z, s));      // x = a + w, +x
    scene.polygons.push_back(test::quad({a, a, a}, Y, X, s));          // z = a, -z
    scene.polygons.push_back(test::quad({a, a, a + w}, X, Y, s));      // z = a + w, +z
    return scene;
}

TEST(HemicubeClosed, BoxWithFloatingBlockRowsReciprocityAndEnergy) {
    const double rho = 0.5;
    const Scene scene = boxWithBlock(rho);
    auto driver = test::makeDriver(scene, "uniform:max_edge=0.125", "hemicube:resolution=256", "direct");
    const Mesh& mesh = driver->mesh();
    FormFactorMatrix& f = driver->formFactors();
    const std::size_t n = mesh.size();
    double worst_row = 0.0;
    // Surface-to-surface A_S F_ST and A_T F_TS.
    const std::size_t surfaces = scene.surfaces.size();
    std::vector<double> exchange(surfaces * surfaces, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
        const auto row = f.row(i);
        worst_row = std::max(worst_row, std::abs(std::accumulate(row.begin(), row.end(), 0.0) - 1.0));
        for (std::size_t j = 0; j < n; ++j)
            exchange[mesh.elements[i].surface * surfaces + mesh.elements[j].surface] += mesh.elements[i].area * row[j];
    }
    double worst_reciprocity = 0.0;
    for (std::size_t s = 0; s < surfaces; ++s)
        for (std::size_t t = s + 1; t < surfaces; ++t) {
            const double st = exchange[s * surfaces + t], ts = exchange[t * surfaces + s];
            if (st + ts > 0) worst_reciprocity = std::max(worst_reciprocity, std::abs(st - ts) / (0.5 * (st + ts)));
        }
    std::printf("    %zu elements: worst |row sum - 1| %.2e, worst surface reciprocity %.2e\n", n, worst_row,
                worst_reciprocity);
    EXPECT_LT(worst_row, 2e-3);
    EXPECT_LT(worst_reciprocity, 0.03);

    driver->solve();
    const auto snapshot = driver->latest();
    double ab = 0.0, ae = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        ab += mesh.elements[i].area * snapshot->radiosity[i].r;
        ae += mesh.elements[i].area * mesh.elements[i].emission.r;
    }
    const double expected = ae / (1.0 - rho);
    std::printf("    sum A B = %.6f, sum A E / (1 - rho) = %.6f (%.2e)\n", ab, expected, ab / expected - 1.0);
    EXPECT_NEAR(ab / expected, 1.0, 0.01);
}

TEST(HemicubeThreads, SameNumbersWhateverTheThreadCount) {
    const Scene scene = boxWithBlock(0.5);
    std::vector<std::vector<double>> rows[2];
    std::vector<Rgb> radiosity[2];
    for (int k = 0; k < 2; ++k) {
        DriverOptions options;
        options.threads = k + 1;
        auto driver = test::makeDriver(scene, "uniform:max_edge=0.2", "hemicube:resolution=64", "direct", options);
        driver->solve();
        FormFactorMatrix& f = driver->formFactors();
        for (std::size_t i = 0; i < f.size(); ++i) {
            const auto row = f.row(i);
            rows[k].emplace_back(row.begin(), row.end());
        }
        radiosity[k] = driver->latest()->radiosity;
    }
    EXPECT_EQ(rows[0], rows[1]);
    ASSERT_EQ(radiosity[0].size(), radiosity[1].size());
    for (std::size_t i = 0; i < radiosity[0].size(); ++i) EXPECT_EQ(radiosity[0][i], radiosity[1][i]);
}

TEST(HemicubeItemBuffer, FacesHaveTheirSizesAndDeltaFormFactorsSumToOne) {
    const Mesh mesh = meshOf(test::boxRoom(0.5, 1.0, 0.0), "uniform:max_edge=0.5");
    const int n = 64;
    const HemicubeView view = renderHemicube(mesh, 3, n);
    EXPECT_NEAR(glm::dot(view.u, view.normal), 0.0, 1e-15);
    EXPECT_NEAR(glm::dot(glm::cross(view.u, view.v), view.normal), 1.0, 1e-15);
    double total = 0.0;
    std::vector<double> from_view(mesh.size(), 0.0);
    for (int f = 0; f < 5; ++f) {
        const HemicubeFace& face = view.faces[f];
        EXPECT_EQ(face.width, n);
        EXPECT_EQ(face.height, f == 0 ? n : n / 2);
        ASSERT_EQ(face.element.size(), std::size_t(face.width) * face.height);
        ASSERT_EQ(face.delta_form_factor.size(), face.element.size());
        for (std::size_t p = 0; p < face.element.size(); ++p) {
            total += face.delta_form_factor[p];
            EXPECT_GE(face.element[p], 0);  // a closed room: every pixel sees an element
            if (face.element[p] >= 0) from_view[face.element[p]] += face.delta_form_factor[p];
        }
    }
    EXPECT_NEAR(total, 1.0, 1e-6);
    // The row is the item buffer summed.
    HemicubeFormFactors kernel(n);
    kernel.prepare(mesh, RunContext{});
    const auto row = rowOf(kernel, mesh, 3);
    for (std::size_t j = 0; j < mesh.size(); ++j) EXPECT_NEAR(row[j], from_view[j], 1e-12);
}

TEST(HemicubeItemBuffer, AnalyticTableAndMidpointSums) {
    double previous = 1.0;
    for (int n : {8, 32, 128, 512}) {
        const auto table = hemicubeDeltaTable(n);
        double exact = 0.0, midpoint = 0.0, top = 0.0;
        for (int f = 0; f < 5; ++f) {
            const int height = f == 0 ? n : n / 2;
            ASSERT_EQ(table->face[f].size(), std::size_t(n) * height);
            for (int r = 0; r < height; ++r)
                for (int c = 0; c < n; ++c) {
                    exact += table->face[f][std::size_t(r) * n + c];
                    if (f == 0) top += table->face[f][std::size_t(r) * n + c];
                    const double m = hemicubeMidpointDeltaFormFactor(f, c, r, n);
                    midpoint += m;
                    // Each pixel's midpoint value is close to its integral.
                    EXPECT_NEAR(m, table->face[f][std::size_t(r) * n + c], 2.0 / (double(n) * n * n) + 1e-9);
                }
        }
        std::printf("    N = %3d  exact sum %.12f  midpoint sum %.9f  top face %.9f\n", n, exact, midpoint, top);
        EXPECT_NEAR(exact, 1.0, 1e-6);
        const double error = std::abs(midpoint - 1.0);
        EXPECT_LT(error, previous);
        EXPECT_LT(error, 2.0 / (double(n) * n));
        previous = error;
        // Top face: 4 F(1, 1) = (2 sqrt(2) / pi) atan(1 / sqrt(2)).
        EXPECT_NEAR(top, 2.0 * std::sqrt(2.0) / M_PI * std::atan(1.0 / std::sqrt(2.0)), 1e-6);
    }
}

// A small light (0.2 x 0.2 at height 1, facing down) over a 2 x 2 floor of 64 elements, at a
// coarse resolution (16) where the floor's hemicubes see the light with a handful of pixels.
// With reciprocal_emitters the light's column comes from its own row, A_i F_ie = A_e F_ei
// exactly, and the direct light's form factors are nearer the exact area-to-area values.
TEST(HemicubeReciprocalEmitters, SmallLightColumnComesFromTheLightsRow) {
    const Scene scene = sceneOf({rectangle(0.9, 1.1, 0.9, 1.1, 1.0, false), rectangle(0, 2, 0, 2, 0, true)}, 0.5, 1.0);
    std::vector<double> errors;
    for (const char* reciprocal : {"false", "true"}) {
        auto driver = test::makeDriver(scene, "uniform:max_edge=0.25",
                                       std::string("hemicube:resolution=16,reciprocal_emitters=") + reciprocal, "direct");
        const Mesh& mesh = driver->mesh();
        ASSERT_EQ(mesh.size(), 65u);
        ASSERT_EQ(mesh.elements[0].polygon, 0);  // the light, one element
        FormFactorMatrix& f = driver->formFactors();
        const double light_area = mesh.elements[0].area;
        double error = 0.0, total = 0.0, worst_reciprocity = 0.0;
        for (std::size_t i = 1; i < mesh.size(); ++i) {
            const Element& e = mesh.elements[i];
            std::vector<Vec3> receiver, light;
            for (int v : e.vertex_ids) receiver.push_back(mesh.points[std::size_t(v)]);
            for (int v : mesh.elements[0].vertex_ids) light.push_back(mesh.points[std::size_t(v)]);
            const double exact = exactFormFactor(receiver, light);  // area-to-area F_ie
            error += e.area * std::abs(f.at(i, 0) - exact);
            total += e.area * exact;
            worst_reciprocity = std::max(worst_reciprocity, std::abs(e.area * f.at(i, 0) - light_area * f.at(0, i)));
        }
        errors.push_back(error / total);
        std::printf("    reciprocal_emitters=%s: area-weighted |F_ie - exact| / F = %.4f, worst |A_i F_ie - A_e F_ei| = %.2e\n",
                    reciprocal, error / total, worst_reciprocity);
        if (std::string(reciprocal) == "true") EXPECT_LT(worst_reciprocity, 1e-15);
    }
    EXPECT_LT(errors[1], 0.5 * errors[0]);
}

// A receiver much smaller than the light (0.05 x 0.05 under a 0.5 x 0.5 light, one element
// each) keeps its own row: there the light is the larger image, and the light's hemicube would
// see the receiver with a few pixels.
TEST(HemicubeReciprocalEmitters, AReceiverSmallerThanTheLightKeepsItsOwnRow) {
    const Scene scene = sceneOf({rectangle(0.75, 1.25, 0.75, 1.25, 1.0, false), rectangle(0.975, 1.025, 0.975, 1.025, 0, true),
                                 rectangle(3, 5, 0, 2, 0, true)},
                                0.5, 1.0);
    std::vector<double> values;
    for (const char* reciprocal : {"false", "true"}) {
        auto driver = test::makeDriver(scene, "none", std::string("hemicube:resolution=16,reciprocal_emitters=") + reciprocal,
                                       "direct");
        values.push_back(driver->formFactors().at(1, 0));
    }
    EXPECT_GT(values[0], 0.0);
    EXPECT_EQ(values[0], values[1]);
}

// Emitters that are not small (the floor of a box: 1/6 of its area) keep the gathered rows,
// which sum to 1 in a closed scene (what makes gathering exact in a furnace).
TEST(HemicubeReciprocalEmitters, LargeEmittersKeepTheGatheredRows) {
    const Mesh mesh = meshOf(test::boxRoom(0.5, 1.0, 0.0), "uniform:max_edge=0.25");
    std::vector<std::unique_ptr<FormFactorKernel>> kernels;
    for (const char* reciprocal : {"false", "true"}) {
        const auto choice =
            chooseKernel<FormFactorKernel>(std::string("hemicube:resolution=32,reciprocal_emitters=") + reciprocal, "test");
        kernels.push_back(choice.entry->create(choice.params));
        kernels.back()->prepare(mesh, RunContext{});
    }
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        std::vector<double> gathered(mesh.size(), 0.0), reciprocal(mesh.size(), 0.0);
        kernels[0]->computeRow(i, gathered, RunContext{});
        kernels[1]->computeRow(i, reciprocal, RunContext{});
        EXPECT_EQ(gathered, reciprocal) << "row " << i;
    }
}

TEST(HemicubeParameters, ResolutionMustBeEven) {
    EXPECT_THROW(HemicubeFormFactors(127), UserError);
    EXPECT_THROW(HemicubeFormFactors(4), UserError);
    EXPECT_NO_THROW(HemicubeFormFactors(8));
    auto choice = chooseKernel<FormFactorKernel>("hemicube:resolution=96", "test");
    auto kernel = choice.entry->create(choice.params);
    EXPECT_TRUE(kernel->accountsForOcclusion());
    EXPECT_EQ(dynamic_cast<HemicubeFormFactors&>(*kernel).resolution(), 96);
}

}  // namespace
}  // namespace rad

namespace rad {
namespace {

// touching=exact: in the closed furnace (B = 2 at rho 0.5 on every element, REFERENCE.md)
// shooting uses a row's entries as columns, F_ji = F_ij A_i / A_j, which only reciprocal rows
// make right per element. The hemicube's centroid values are not reciprocal where they err most
// (touching pairs, -5% for perpendicular squares sharing an edge): Southwell is off by 1.97% per
// element on the default mesh (1,944 elements), 0.54% with touching=exact (0.86% on adaptive's
// 150, 0.63% on discontinuity's 600). Gathering stays exact, as the rows keep their sums.
TEST(HemicubeTouching, ExactTouchingPairsHoldTheFurnacePerElementForShootingAndGathering) {
    const Scene scene = test::boxRoom(0.5, 1.0, 1.0);
    double worst_plain = 0.0;
    for (const char* form_factors : {"hemicube:touching=hemicube", "hemicube:touching=exact"}) {
        for (const char* solver : {"southwell:tolerance=1e-9,max_iterations=10000000", "gauss_seidel:tolerance=1e-9"}) {
            auto driver = test::makeDriver(scene, "uniform:max_edge=0.1", form_factors, solver);
            ASSERT_TRUE(driver->solve().converged) << form_factors << " " << solver;
            double worst = 0.0;
            for (const Rgb& b : driver->latest()->radiosity) worst = std::max(worst, std::abs(b.r - 2.0) / 2.0);
            if (std::string(form_factors) == "hemicube:touching=hemicube") {
                if (std::string(solver).rfind("southwell", 0) == 0) worst_plain = worst;
                continue;
            }
            EXPECT_LT(worst, 0.01) << form_factors << " " << solver;  // measured: 0.5% (southwell), 0.00% (gauss_seidel)
            // Every row keeps the hemicube's sum: 1 in a closed room.
            FormFactorMatrix& f = driver->formFactors();
            for (std::size_t i = 0; i < f.size(); ++i) {
                const auto row = f.row(i);
                EXPECT_NEAR(std::accumulate(row.begin(), row.end(), 0.0), 1.0, 1e-6) << "row " << i;
            }
        }
    }
    EXPECT_GT(worst_plain, 0.015);  // the plain hemicube's shots: measured 1.9%
}

}  // namespace
}  // namespace rad
