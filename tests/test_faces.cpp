// A surface's faces (core/faces.h) and the error per face (accuracy/error_measure.h): a block
// is one surface of five faces, and a face far off is not hidden by its surface's mean.
#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "accuracy/error_measure.h"
#include "accuracy/path_tracer.h"
#include "accuracy/reference.h"
#include "core/faces.h"
#include "core/stages.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace rad {
namespace {

using test::quad;

std::vector<std::string> namesOf(const SurfaceFaces& faces) {
    std::vector<std::string> out;
    for (const Face& f : faces.faces) out.push_back(f.name);
    return out;
}

// A unit cube seen from inside, every side in ONE surface "box".
Scene oneSurfaceBox() {
    Scene scene = test::boxRoom(0.5, 1.0, 1.0);
    for (InputPolygon& p : scene.polygons) p.surface = 0;
    scene.surfaces.resize(1);
    scene.surfaces[0].name = "box";
    return scene;
}

TEST(Faces, ABoxInOneSurfaceHasSixFacesNamedByTheirNormals) {
    const Scene scene = oneSurfaceBox();
    const SurfaceFaces faces = findFaces(scene.surfaces, scene.polygons);
    ASSERT_EQ(faces.faces.size(), 6u);
    // boxRoom's order: floor (+y inward), ceiling (-y), wall_x0 (+x), wall_x1 (-x), wall_z0 (+z), wall_z1 (-z).
    EXPECT_EQ(namesOf(faces), (std::vector<std::string>{"box/+y", "box/-y", "box/+x", "box/-x", "box/+z", "box/-z"}));
    for (std::size_t k = 0; k < 6; ++k) {
        EXPECT_EQ(faces.face_of_polygon[k], int(k));
        EXPECT_NEAR(faces.faces[k].area, 1.0, 1e-12);
    }
}

TEST(Faces, ASurfaceOfOneFaceIsNamedLikeTheSurface) {
    const Scene scene = test::boxRoom(0.5, 1.0, 1.0);
    const SurfaceFaces faces = findFaces(scene.surfaces, scene.polygons);
    EXPECT_EQ(namesOf(faces),
              (std::vector<std::string>{"floor", "ceiling", "wall_x0", "wall_x1", "wall_z0", "wall_z1"}));
}

TEST(Faces, CoplanarPolygonsJoinWhenTheyTouchAndStayApartWhenTheyDoNot) {
    Scene scene;
    scene.surfaces.push_back({"plates", Rgb(0.5), Rgb(0.0)});
    // Two unit squares side by side (sharing an edge) and a third one apart, all at z = 0 facing +z.
    scene.polygons.push_back(quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0));
    scene.polygons.push_back(quad({1, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0));
    scene.polygons.push_back(quad({3, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0));
    const SurfaceFaces faces = findFaces(scene.surfaces, scene.polygons);
    ASSERT_EQ(faces.faces.size(), 2u);
    EXPECT_EQ(namesOf(faces), (std::vector<std::string>{"plates/+z", "plates/+z#2"}));
    EXPECT_EQ(faces.faces[0].polygons, (std::vector<int>{0, 1}));
    EXPECT_NEAR(faces.faces[0].area, 2.0, 1e-12);
    EXPECT_EQ(faces.face_of_polygon[2], 1);
}

TEST(Faces, ATessellatedCurvedSurfaceIsOneFace) {
    Scene scene;
    scene.surfaces.push_back({"cylinder", Rgb(0.5), Rgb(0.0)});
    const int n = 48;  // more than kMaxFacesPerSurface sides, each its own plane
    for (int k = 0; k < n; ++k) {
        const double a = 2.0 * M_PI * k / n, b = 2.0 * M_PI * (k + 1) / n;
        const Vec3 p(std::cos(a), 0, std::sin(a)), q(std::cos(b), 0, std::sin(b));
        scene.polygons.push_back(quad(p, {0, 1, 0}, q - p, 0));
    }
    const SurfaceFaces faces = findFaces(scene.surfaces, scene.polygons);
    ASSERT_EQ(faces.faces.size(), 1u);
    EXPECT_EQ(faces.faces[0].name, "cylinder");
    EXPECT_EQ(faces.faces[0].polygons.size(), std::size_t(n));
}

TEST(Faces, TheCornellBoxHasFiveFacesPerBlockAndItsRedWallIsOne) {
    const Scene scene = loadScene(std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    const SurfaceFaces faces = findFaces(scene.surfaces, scene.polygons);
    std::map<std::string, int> per_surface;
    for (const Face& f : faces.faces) ++per_surface[scene.surfaces[std::size_t(f.surface)].name];
    for (const auto& [name, count] : per_surface)
        EXPECT_EQ(count, name.find("block") != std::string::npos ? 5 : 1) << name;
    EXPECT_EQ(faces.faces.size(), scene.surfaces.size() + 8);  // two blocks of five faces each
}

// The error per face sees one side of a block that the surface's mean averages away.
TEST(ErrorMeasure, TheWorstFaceIsNamedAndNotHiddenByItsSurfacesMean) {
    const Scene scene = oneSurfaceBox();
    const StageChoice<Mesher> none = chooseKernel<Mesher>("none", "test");
    const Mesh mesh = none.entry->create(none.params)->build(scene, RunContext{});
    Reference reference;
    reference.scene_name = "box";
    reference.surfaces.push_back({"box", 6.0, Rgb(2.0), Rgb(0.0), 0});
    const SurfaceFaces faces = findFaces(scene.surfaces, scene.polygons);
    for (const Face& f : faces.faces) reference.faces.push_back({f.name, 0, f.area, Rgb(2.0), Rgb(0.0), 0});
    // Face +x 10% high, face -x 10% low: the surface's mean is exact.
    std::vector<Rgb> b(mesh.size(), Rgb(2.0));
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const std::string& name = faces.faces[std::size_t(faces.face_of_polygon[std::size_t(mesh.elements[i].polygon)])].name;
        if (name == "box/+x") b[i] = Rgb(2.2);
        if (name == "box/-x") b[i] = Rgb(1.8);
    }
    const ErrorReport report = measureError(mesh, b, reference);
    EXPECT_NEAR(report.surface_max, 0.0, 1e-12);
    ASSERT_TRUE(report.facesMeasured());
    EXPECT_NEAR(report.face_max, 0.1, 1e-12);
    EXPECT_TRUE(report.worst_face == "box/+x" || report.worst_face == "box/-x") << report.worst_face;
    EXPECT_NEAR(report.face_mean, 2.0 * 0.1 / 6.0, 1e-12);
    EXPECT_DOUBLE_EQ(report.worstError(), report.face_max);
    EXPECT_NE(report.summaryLine().find("worst face box/"), std::string::npos) << report.summaryLine();
    const nlohmann::json json = report.toJson();
    EXPECT_EQ(json["faces"].size(), 6u);
    EXPECT_NEAR(json["face_max"].get<double>(), 0.1, 1e-12);

    // A reference without faces (schema 1), or of other faces: no face error, the surface's stands.
    Reference without = reference;
    without.faces.clear();
    const ErrorReport surfaces_only = measureError(mesh, b, without);
    EXPECT_FALSE(surfaces_only.facesMeasured());
    EXPECT_DOUBLE_EQ(surfaces_only.worstError(), surfaces_only.surface_max);
    Reference other = reference;
    other.faces[0].name = "box/elsewhere";
    EXPECT_FALSE(measureError(mesh, b, other).facesMeasured());
}

TEST(ReferencePathTracer, FacesOfABoxInOneSurfaceEachGetTheFurnacesValue) {
    Scene scene = oneSurfaceBox();  // rho 0.5, E 1: B = 2 everywhere
    PathTracerOptions options;
    options.probes_per_surface = 4;
    options.paths_per_probe = 256;
    options.min_paths_per_surface = 4096;
    options.max_paths_per_surface = 4096;
    const Reference reference = computeReference(scene, options, RunContext{});
    ASSERT_EQ(reference.faces.size(), 6u);
    for (const ReferenceFace& f : reference.faces) {
        EXPECT_NEAR(f.area, 1.0, 1e-12) << f.name;
        EXPECT_GE(f.paths, 4096) << f.name;
        for (int c = 0; c < 3; ++c) {
            EXPECT_GT(f.standard_error[c], 0.0);
            EXPECT_NEAR(f.mean[c], 2.0, 4.0 * f.standard_error[c]) << f.name;
        }
    }
    // Round trip through the file's JSON.
    const Reference back = Reference::fromJson(reference.toJson(), "test");
    ASSERT_EQ(back.faces.size(), 6u);
    EXPECT_EQ(back.faces[3].name, reference.faces[3].name);
    EXPECT_EQ(back.faces[3].mean, reference.faces[3].mean);
}

}  // namespace
}  // namespace rad
