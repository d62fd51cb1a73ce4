// Tests of the scene loader (kernels/scene): every shipped scene under scenes/ loads with
// the geometry, materials, orientations and camera its description states, and a corpus
// of bad inputs (written to a temporary folder) fails with one-line "file:line: what"
// messages.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <unistd.h>

#include "core/errors.h"
#include "core/geometry.h"
#include "core/context.h"
#include "core/driver.h"
#include "scene/scene_loader.h"

namespace {

using rad::Rgb;
using rad::Scene;
using rad::Vec3;

const double kPi = 3.14159265358979323846;

std::string scenePath(const std::string& name) {
    return std::string(RAD_SOURCE_DIR) + "/scenes/" + name + "/" + name + ".json";
}

int surfaceId(const Scene& scene, const std::string& name) {
    for (std::size_t i = 0; i < scene.surfaces.size(); ++i)
        if (scene.surfaces[i].name == name) return int(i);
    ADD_FAILURE() << "no surface " << name;
    return -1;
}

double surfaceArea(const Scene& scene, const std::string& name) {
    const int id = surfaceId(scene, name);
    double area = 0.0;
    for (const auto& p : scene.polygons)
        if (p.surface == id) area += rad::polygonArea(p.vertices);
    return area;
}

std::vector<const rad::InputPolygon*> polygonsOf(const Scene& scene, const std::string& name) {
    const int id = surfaceId(scene, name);
    std::vector<const rad::InputPolygon*> out;
    for (const auto& p : scene.polygons)
        if (p.surface == id) out.push_back(&p);
    return out;
}

void expectRgb(const Rgb& actual, const Rgb& expected, double tolerance = 1e-12) {
    EXPECT_NEAR(actual.r, expected.r, tolerance);
    EXPECT_NEAR(actual.g, expected.g, tolerance);
    EXPECT_NEAR(actual.b, expected.b, tolerance);
}

// The text of line `line` (1-based) of a file.
std::string lineOfFile(const std::string& file, int line) {
    std::ifstream in(file);
    std::string text;
    for (int i = 0; i < line && std::getline(in, text); ++i) {
    }
    return text;
}

const std::vector<std::string> kShipped = {"cornell_box",   "cornell_box_empty",
                                           "parallel_squares", "perpendicular_squares",
                                           "furnace_cube",  "cube_room",
                                           "shadow_plates"};

TEST(SceneLoader, EveryShippedSceneLoads) {
    for (const std::string& name : kShipped) {
        SCOPED_TRACE(name);
        const std::string path = scenePath(name);
        Scene scene;
        ASSERT_NO_THROW(scene = rad::loadScene(path));
        EXPECT_EQ(scene.name, name);
        EXPECT_EQ(scene.path, path);
        EXPECT_FALSE(scene.polygons.empty());
        EXPECT_FALSE(scene.surfaces.empty());
        EXPECT_TRUE(scene.camera.has_value());
        for (const auto& p : scene.polygons) {
            EXPECT_GE(p.vertices.size(), 3u);
            EXPECT_GT(rad::polygonArea(p.vertices), 0.0);
            EXPECT_LE(rad::nonPlanarity(p.vertices), 1e-5);
            EXPECT_TRUE(rad::isConvex(p.vertices));
            EXPECT_GT(p.where.line, 0);
            EXPECT_GE(p.surface, 0);
            EXPECT_LT(p.surface, int(scene.surfaces.size()));
        }
        for (const auto& s : scene.surfaces) {
            for (int c = 0; c < 3; ++c) {
                EXPECT_GE(s.reflectance[c], 0.0);
                EXPECT_LE(s.reflectance[c], 1.0);
                EXPECT_GE(s.emitted_radiosity[c], 0.0);
            }
        }
    }
}

TEST(SceneLoader, CornellBoxGeometryAndMaterials) {
    const Scene scene = rad::loadScene(scenePath("cornell_box"));
    std::set<std::string> names;
    for (const auto& s : scene.surfaces) names.insert(s.name);
    EXPECT_EQ(names, (std::set<std::string>{"floor", "ceiling", "back_wall", "red_wall",
                                            "green_wall", "light", "short_block",
                                            "tall_block"}));
    // Areas in square metres.
    EXPECT_NEAR(surfaceArea(scene, "floor"), 0.5592 * (0.5528 + 0.5496) / 2, 1e-12);
    EXPECT_NEAR(surfaceArea(scene, "light"), 0.130 * 0.105, 1e-12);
    EXPECT_NEAR(surfaceArea(scene, "ceiling"), 0.556 * 0.5592 - 0.130 * 0.105, 1e-12);
    EXPECT_NEAR(surfaceArea(scene, "back_wall"), 0.5488 * (0.5496 + 0.556) / 2, 1e-12);
    EXPECT_NEAR(surfaceArea(scene, "green_wall"), 0.5488 * 0.5592, 1e-12);
    EXPECT_EQ(polygonsOf(scene, "ceiling").size(), 4u);
    EXPECT_EQ(polygonsOf(scene, "short_block").size(), 5u);
    EXPECT_EQ(polygonsOf(scene, "tall_block").size(), 5u);

    // Materials.
    const Rgb white(0.725, 0.71, 0.68), red(0.63, 0.065, 0.05), green(0.14, 0.45, 0.091);
    for (const char* n : {"floor", "ceiling", "back_wall", "short_block", "tall_block"}) {
        expectRgb(scene.surfaces[surfaceId(scene, n)].reflectance, white);
        expectRgb(scene.surfaces[surfaceId(scene, n)].emitted_radiosity, Rgb(0.0));
    }
    expectRgb(scene.surfaces[surfaceId(scene, "red_wall")].reflectance, red);
    expectRgb(scene.surfaces[surfaceId(scene, "green_wall")].reflectance, green);
    const auto& light = scene.surfaces[surfaceId(scene, "light")];
    expectRgb(light.reflectance, Rgb(0.78));
    expectRgb(light.emitted_radiosity, kPi * Rgb(17.0, 12.0, 4.0), 1e-11);

    // Camera and pipeline from the JSON file.
    ASSERT_TRUE(scene.camera.has_value());
    const Vec3 position = scene.camera->position, look_at = scene.camera->look_at;
    EXPECT_NEAR(position.x, 0.278, 1e-12);
    EXPECT_NEAR(position.y, 0.273, 1e-12);
    EXPECT_NEAR(position.z, -0.8, 1e-12);
    EXPECT_NEAR(glm::length(glm::normalize(look_at - position) - Vec3(0, 0, 1)), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(scene.camera->up - Vec3(0, 1, 0)), 0.0, 1e-12);
    EXPECT_NEAR(scene.camera->vertical_fov_degrees, 39.3077, 1e-12);
    EXPECT_EQ(scene.pipeline.mesher.value_or(""), "uniform:max_edge=0.05");
    EXPECT_EQ(scene.pipeline.form_factors.value_or(""), "hemicube:resolution=128");
    EXPECT_EQ(scene.pipeline.solver.value_or(""), "southwell");

    // Every polygon names a face line of the OBJ file.
    for (const auto& p : scene.polygons) {
        EXPECT_NE(p.where.file.find("cornell_box.obj"), std::string::npos);
        EXPECT_EQ(lineOfFile(p.where.file, p.where.line).substr(0, 2), "f ") << p.where.str();
    }
}

TEST(SceneLoader, CornellBoxRedWallIsSplitWithAWarning) {
    const Scene scene = rad::loadScene(scenePath("cornell_box"));
    const auto red = polygonsOf(scene, "red_wall");
    ASSERT_EQ(red.size(), 2u);
    for (const auto* p : red) EXPECT_EQ(p->vertices.size(), 3u);
    EXPECT_NEAR(rad::polygonArea(red[0]->vertices) + rad::polygonArea(red[1]->vertices),
                0.5592 * 0.5488, 2e-4);  // a slightly skewed 559.2 x 548.8 mm wall
    const std::string expected = red[0]->where.str() + ":";
    int matching = 0;
    for (const std::string& w : scene.warnings)
        if (w.find(expected) == 0 && w.find("not planar") != std::string::npos) ++matching;
    EXPECT_EQ(matching, 1) << "expected one warning starting with " << expected;
    EXPECT_EQ(scene.warnings.size(), 1u);  // nothing else is repaired
}

TEST(SceneLoader, CornellBoxOrientations) {
    for (const char* name : {"cornell_box", "cornell_box_empty"}) {
        SCOPED_TRACE(name);
        const Scene scene = rad::loadScene(scenePath(name));
        const Vec3 room_centre(0.278, 0.2744, 0.2796);
        std::map<int, Vec3> block_centre;
        std::map<int, int> block_count;
        for (const auto& p : scene.polygons)
            for (const Vec3& v : p.vertices) {
                block_centre[p.surface] += v;
                block_count[p.surface] += 1;
            }
        for (const auto& p : scene.polygons) {
            const std::string& s = scene.surfaces[p.surface].name;
            const Vec3 n = rad::polygonUnitNormal(p.vertices);
            const Vec3 c = rad::polygonCentroid(p.vertices);
            if (s == "short_block" || s == "tall_block") {
                const Vec3 centre = block_centre[p.surface] / double(block_count[p.surface]);
                EXPECT_GT(glm::dot(n, c - centre), 0.0) << s << " at " << p.where.str();
            } else {
                EXPECT_GT(glm::dot(n, room_centre - c), 0.0) << s << " at " << p.where.str();
            }
            if (s == "light" || s == "ceiling") {
                EXPECT_NEAR(glm::length(n - Vec3(0, -1, 0)), 0.0, 1e-12) << s;
            }
            if (s == "floor") {
                EXPECT_NEAR(glm::length(n - Vec3(0, 1, 0)), 0.0, 1e-12);
            }
        }
    }
}

TEST(SceneLoader, CornellBoxEmptyHasNoBlocks) {
    const Scene scene = rad::loadScene(scenePath("cornell_box_empty"));
    EXPECT_EQ(scene.surfaces.size(), 6u);
    for (const auto& s : scene.surfaces) EXPECT_EQ(s.name.find("block"), std::string::npos);
    EXPECT_NEAR(surfaceArea(scene, "ceiling"), 0.556 * 0.5592 - 0.130 * 0.105, 1e-12);
}

TEST(SceneLoader, ObjLoadsDirectly) {
    const std::string path = std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.obj";
    const Scene scene = rad::loadScene(path);
    EXPECT_EQ(scene.name, "cornell_box");
    EXPECT_EQ(scene.path, path);
    EXPECT_FALSE(scene.camera.has_value());
    EXPECT_FALSE(scene.pipeline.mesher.has_value());
    EXPECT_EQ(scene.surfaces.size(), 8u);
}

// Surfaces, areas, unit normals and emitters of the small analytic scenes.
TEST(SceneLoader, AnalyticScenes) {
    {
        const Scene s = rad::loadScene(scenePath("parallel_squares"));
        ASSERT_EQ(s.polygons.size(), 2u);
        expectRgb(s.surfaces[surfaceId(s, "emitter")].emitted_radiosity, Rgb(1.0));
        expectRgb(s.surfaces[surfaceId(s, "receiver")].emitted_radiosity, Rgb(0.0));
        for (const auto& surf : s.surfaces) expectRgb(surf.reflectance, Rgb(0.5));
        const auto e = polygonsOf(s, "emitter")[0], r = polygonsOf(s, "receiver")[0];
        EXPECT_DOUBLE_EQ(rad::polygonArea(e->vertices), 1.0);
        EXPECT_DOUBLE_EQ(rad::polygonArea(r->vertices), 1.0);
        EXPECT_EQ(rad::polygonUnitNormal(e->vertices), Vec3(0, 0, 1));
        EXPECT_EQ(rad::polygonUnitNormal(r->vertices), Vec3(0, 0, -1));
    }
    {
        const Scene s = rad::loadScene(scenePath("perpendicular_squares"));
        ASSERT_EQ(s.polygons.size(), 2u);
        expectRgb(s.surfaces[surfaceId(s, "floor")].emitted_radiosity, Rgb(1.0));
        expectRgb(s.surfaces[surfaceId(s, "wall")].emitted_radiosity, Rgb(0.0));
        EXPECT_EQ(rad::polygonUnitNormal(polygonsOf(s, "floor")[0]->vertices), Vec3(0, 1, 0));
        EXPECT_EQ(rad::polygonUnitNormal(polygonsOf(s, "wall")[0]->vertices), Vec3(0, 0, 1));
    }
    for (const char* name : {"furnace_cube", "cube_room"}) {
        SCOPED_TRACE(name);
        const Scene s = rad::loadScene(scenePath(name));
        ASSERT_EQ(s.surfaces.size(), 6u);
        ASSERT_EQ(s.polygons.size(), 6u);
        double total = 0.0;
        for (const auto& p : s.polygons) {
            total += rad::polygonArea(p.vertices);
            const Vec3 n = rad::polygonUnitNormal(p.vertices);
            const Vec3 c = rad::polygonCentroid(p.vertices);
            EXPECT_NEAR(glm::dot(n, Vec3(0.5) - c), 0.5, 1e-15);  // faces the centre
            const auto& surf = s.surfaces[p.surface];
            expectRgb(surf.reflectance, Rgb(0.5));
            const bool emits = std::string(name) == "furnace_cube" || surf.name == "floor";
            expectRgb(surf.emitted_radiosity, Rgb(emits ? 1.0 : 0.0));
        }
        EXPECT_DOUBLE_EQ(total, 6.0);
    }
    {
        const Scene s = rad::loadScene(scenePath("shadow_plates"));
        ASSERT_EQ(s.polygons.size(), 4u);
        const auto e = polygonsOf(s, "emitter"), b = polygonsOf(s, "blocker"),
                   r = polygonsOf(s, "receiver");
        ASSERT_EQ(b.size(), 2u);
        EXPECT_EQ(rad::polygonUnitNormal(e[0]->vertices), Vec3(0, -1, 0));
        EXPECT_EQ(rad::polygonUnitNormal(r[0]->vertices), Vec3(0, 1, 0));
        EXPECT_EQ(rad::polygonUnitNormal(b[0]->vertices), -rad::polygonUnitNormal(b[1]->vertices));
        EXPECT_NEAR(rad::polygonArea(b[0]->vertices), 0.36, 1e-15);
        EXPECT_NEAR(rad::polygonArea(e[0]->vertices), 1.0, 1e-15);
        expectRgb(s.surfaces[surfaceId(s, "emitter")].emitted_radiosity, Rgb(1.0));
        expectRgb(s.surfaces[surfaceId(s, "receiver")].reflectance, Rgb(0.5));
        expectRgb(s.surfaces[surfaceId(s, "blocker")].reflectance, Rgb(0.0));
    }
}

// ---- Small files written to a temporary folder ---------------------------------------

class SceneLoaderFiles : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = std::filesystem::temp_directory_path() /
               ("rad_scene_loader_" + std::to_string(::getpid()) + "_" + info->name());
        std::filesystem::remove_all(dir_);
        std::filesystem::create_directories(dir_);
    }
    void TearDown() override { std::filesystem::remove_all(dir_); }

    std::string write(const std::string& name, const std::string& text) {
        const std::string path = (dir_ / name).string();
        std::ofstream(path) << text;
        return path;
    }
    // The UserError message of loading `path` ("" if it loads).
    static std::string errorOf(const std::string& path) {
        try {
            rad::loadScene(path);
        } catch (const rad::UserError& e) {
            const std::string message = e.what();
            EXPECT_EQ(message.find('\n'), std::string::npos) << "not one line: " << message;
            return message;
        }
        return "";
    }
    std::filesystem::path dir_;
};

#define EXPECT_CONTAINS(text, part) \
    EXPECT_NE(std::string(text).find(part), std::string::npos) << "in: " << (text)

const char* kSquareObj =
    "v 0 0 0\n"
    "v 1 0 0\n"
    "v 1 1 0\n"
    "v 0 1 0\n";

TEST_F(SceneLoaderFiles, MissingFile) {
    const std::string path = (dir_ / "nope.json").string();
    const std::string message = errorOf(path);
    EXPECT_CONTAINS(message, path + ": cannot open");
    EXPECT_CONTAINS(errorOf((dir_ / "nope.obj").string()), "nope.obj: cannot open");
}

TEST_F(SceneLoaderFiles, UnknownExtension) {
    EXPECT_CONTAINS(errorOf(write("scene.txt", "hello\n")), "scene.txt: unknown scene file type");
}

TEST_F(SceneLoaderFiles, KdAboveOneNamesTheMtlLine) {
    write("bad_kd.mtl", "# materials\nnewmtl white\nKd 0.5 1.2 0.5\n");
    const std::string path =
        write("bad_kd.obj", std::string("mtllib bad_kd.mtl\n") + kSquareObj + "usemtl white\nf 1 2 3 4\n");
    const std::string message = errorOf(path);
    EXPECT_CONTAINS(message, "bad_kd.mtl:3:");
    EXPECT_CONTAINS(message, "outside [0, 1]");
}

TEST_F(SceneLoaderFiles, BadMtlLines) {
    write("a.mtl", "newmtl a\nKe -1 0 0\n");
    EXPECT_CONTAINS(errorOf(write("a.obj", std::string("mtllib a.mtl\n") + kSquareObj +
                                               "usemtl a\nf 1 2 3 4\n")),
                    "a.mtl:2:");
    write("b.mtl", "newmtl b\nKd 0.5 0.5\n");
    EXPECT_CONTAINS(errorOf(write("b.obj", std::string("mtllib b.mtl\n") + kSquareObj +
                                               "usemtl b\nf 1 2 3 4\n")),
                    "b.mtl:2: Kd needs three numbers");
}

TEST_F(SceneLoaderFiles, MalformedFaces) {
    EXPECT_CONTAINS(errorOf(write("f1.obj", std::string(kSquareObj) + "f 1 2 x\n")), "f1.obj:5:");
    EXPECT_CONTAINS(errorOf(write("f2.obj", std::string(kSquareObj) + "\nf 1 2\n")), "f2.obj:6:");
    EXPECT_CONTAINS(errorOf(write("f3.obj", std::string(kSquareObj) + "f 1 2 9\n")),
                    "f3.obj:5: face refers to vertex 9");
    EXPECT_CONTAINS(errorOf(write("f4.obj", std::string(kSquareObj) + "f 1 0 2\n")), "f4.obj:5:");
    EXPECT_CONTAINS(errorOf(write("v1.obj", "v 0 0\n")), "v1.obj:1:");
    EXPECT_CONTAINS(errorOf(write("v2.obj", "v 0 nan 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")),
                    "v2.obj:1:");
}

TEST_F(SceneLoaderFiles, DegenerateFaces) {
    const std::string collinear = errorOf(write("d1.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"));
    EXPECT_CONTAINS(collinear, "d1.obj:4:");
    EXPECT_CONTAINS(collinear, "zero area");
    const std::string repeated = errorOf(write("d2.obj", std::string(kSquareObj) + "f 1 1 2 2\n"));
    EXPECT_CONTAINS(repeated, "d2.obj:5:");
    EXPECT_CONTAINS(repeated, "fewer than 3 distinct");
    // Same point twice under different indices counts as a repeat too.
    EXPECT_CONTAINS(errorOf(write("d3.obj", "v 0 0 0\nv 0 0 0\nv 1 0 0\nf 1 2 3\n")),
                    "d3.obj:4: face has fewer than 3 distinct");
}

TEST_F(SceneLoaderFiles, MaterialReferences) {
    EXPECT_CONTAINS(errorOf(write("m1.obj", std::string("mtllib missing.mtl\n") + kSquareObj +
                                                "f 1 2 3 4\n")),
                    "m1.obj:1: cannot open material library");
    write("m2.mtl", "newmtl a\nKd 0.5 0.5 0.5\n");
    EXPECT_CONTAINS(errorOf(write("m2.obj", std::string("mtllib m2.mtl\n") + kSquareObj +
                                                "usemtl b\nf 1 2 3 4\n")),
                    "m2.obj:6: usemtl 'b': no such material");
}

TEST_F(SceneLoaderFiles, NoPolygons) {
    EXPECT_CONTAINS(errorOf(write("empty.obj", kSquareObj)), "empty.obj: the scene has no polygons");
}

TEST_F(SceneLoaderFiles, SurfaceNamingAndDefaults) {
    write("n.mtl", "newmtl a\nKd 0.1 0.2 0.3\nKe 1 2 3\nnewmtl b\nKd 0.4 0.4 0.4\n");
    const std::string obj = std::string("mtllib n.mtl\n") + kSquareObj +
                            "f 1 2 3\n"           // line 6: no group, object or material
                            "o thing\n"
                            "usemtl a\n"
                            "f 1 3 4\n"           // line 9: object name
                            "g wall\n"
                            "f -4 -3 -2\n"        // line 11: group name, negative indices
                            "usemtl b\n"
                            "f 1 3 4\n"           // line 13: same group, other material
                            "g wall\n"
                            "usemtl a\n"
                            "f 2 3 4\n";          // line 16: back to (wall, a)
    const Scene s = rad::loadScene(write("n.obj", obj));
    ASSERT_EQ(s.surfaces.size(), 4u);
    EXPECT_EQ(s.surfaces[0].name, "default");
    EXPECT_EQ(s.surfaces[1].name, "thing");
    EXPECT_EQ(s.surfaces[2].name, "wall");
    EXPECT_EQ(s.surfaces[3].name, "wall/b");
    expectRgb(s.surfaces[0].reflectance, Rgb(0.5));
    expectRgb(s.surfaces[0].emitted_radiosity, Rgb(0.0));
    expectRgb(s.surfaces[1].reflectance, Rgb(0.1, 0.2, 0.3));
    expectRgb(s.surfaces[1].emitted_radiosity, kPi * Rgb(1, 2, 3), 1e-12);
    expectRgb(s.surfaces[3].reflectance, Rgb(0.4));
    ASSERT_EQ(s.polygons.size(), 5u);
    const int lines[] = {6, 9, 11, 13, 16};
    const int surfaces[] = {0, 1, 2, 3, 2};
    for (int i = 0; i < 5; ++i) {
        EXPECT_EQ(s.polygons[i].where.line, lines[i]);
        EXPECT_EQ(s.polygons[i].surface, surfaces[i]);
    }
    EXPECT_EQ(s.polygons[2].vertices, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}));
    ASSERT_EQ(s.warnings.size(), 1u);  // the face without material, once
    EXPECT_CONTAINS(s.warnings[0], "n.obj:6:");
}

TEST_F(SceneLoaderFiles, NonConvexAndRepeatedVertices) {
    const std::string path = write("shapes.json", R"({
  "surfaces": [
    { "name": "L", "reflectance": [0.2, 0.3, 0.4],
      "polygons": [ [[0,0,0], [2,0,0], [2,1,0], [1,1,0], [1,2,0], [0,2,0]],
                    [[0,0,1], [1,0,1], [1,0,1], [1,1,1], [0,1,1], [0,0,1]] ] }
  ]
})");
    const Scene s = rad::loadScene(path);
    EXPECT_EQ(s.name, "shapes");
    ASSERT_EQ(s.polygons.size(), 5u);  // the L in 4 triangles, the square kept whole
    double l_area = 0.0;
    for (int i = 0; i < 4; ++i) {
        EXPECT_EQ(s.polygons[i].vertices.size(), 3u);
        EXPECT_EQ(rad::polygonUnitNormal(s.polygons[i].vertices), Vec3(0, 0, 1));
        EXPECT_EQ(s.polygons[i].where.line, 4);
        l_area += rad::polygonArea(s.polygons[i].vertices);
    }
    EXPECT_DOUBLE_EQ(l_area, 3.0);
    EXPECT_EQ(s.polygons[4].vertices.size(), 4u);
    EXPECT_EQ(s.polygons[4].where.line, 5);
    EXPECT_TRUE(s.warnings.empty());
    EXPECT_FALSE(s.camera.has_value());
}

const char* kGoodSurface =
    R"({ "name": "a", "reflectance": 0.5, "polygons": [ [[0,0,0],[1,0,0],[0,1,0]] ] })";

TEST_F(SceneLoaderFiles, JsonUnknownKey) {
    const std::string message = errorOf(write("unknown.json", std::string("{\n") +
                                                                  "  \"description\": \"x\",\n"
                                                                  "  \"colour\": 1,\n"
                                                                  "  \"surfaces\": [" +
                                                                  kGoodSurface + "]\n}\n"));
    EXPECT_CONTAINS(message, "unknown.json:3:");
    EXPECT_CONTAINS(message, "\"colour\"");
    EXPECT_CONTAINS(message, "valid keys: description, obj, surfaces, camera, pipeline, expected, materials");
    // Inside a surface and the camera too.
    EXPECT_CONTAINS(errorOf(write("u2.json", "{ \"surfaces\": [\n { \"name\": \"a\", \"rho\": 1,\n"
                                             "   \"reflectance\": 0.5, \"polygons\": [] } ] }")),
                    "u2.json:2: unknown key \"rho\" in a surface; valid keys: name, reflectance");
    EXPECT_CONTAINS(errorOf(write("u3.json", std::string("{ \"surfaces\": [") + kGoodSurface +
                                                 "],\n \"camera\": { \"position\": [0,0,0],\n"
                                                 " \"look_at\": [0,0,1], \"fov\": 3 } }")),
                    "u3.json:3: unknown key \"fov\" in camera");
}

TEST_F(SceneLoaderFiles, JsonSyntaxErrorGivesTheLine) {
    const std::string message = errorOf(write("syntax.json", "{\n"
                                                             "  \"description\": \"x\"\n"
                                                             "  \"surfaces\": []\n"
                                                             "}\n"));
    EXPECT_CONTAINS(message, "syntax.json:3:");
    EXPECT_CONTAINS(message, "JSON syntax error");
    EXPECT_CONTAINS(errorOf(write("trunc.json", "{\n  \"surfaces\": [\n")), "trunc.json:3:");
    EXPECT_CONTAINS(errorOf(write("dup.json", "{\n \"obj\": \"a.obj\",\n \"obj\": \"b.obj\" }")),
                    "dup.json:3: duplicate key \"obj\"");
}

TEST_F(SceneLoaderFiles, JsonBothEmissionKeys) {
    const std::string message = errorOf(write("both.json", R"({ "surfaces": [
  { "name": "lamp", "reflectance": 0.5,
    "emitted_radiance": 1,
    "emitted_radiosity": 3.14,
    "polygons": [ [[0,0,0],[1,0,0],[0,1,0]] ] } ] })"));
    EXPECT_CONTAINS(message, "both.json:4:");
    EXPECT_CONTAINS(message, "not both");
}

TEST_F(SceneLoaderFiles, JsonValueErrors) {
    auto surface = [](const std::string& inner) {
        return "{ \"surfaces\": [\n{ \"name\": \"a\", " + inner + " } ] }";
    };
    const std::string tri = "\"polygons\": [ [[0,0,0],[1,0,0],[0,1,0]] ]";
    EXPECT_CONTAINS(errorOf(write("r1.json", surface("\"reflectance\": [0.5, 1.5, 0],\n" + tri))),
                    "r1.json:2: surface \"a\": green reflectance 1.5 is outside [0, 1]");
    EXPECT_CONTAINS(errorOf(write("r2.json", surface("\"reflectance\": \"grey\", " + tri))),
                    "r2.json:2: surface \"a\" reflectance must be a number or an array");
    EXPECT_CONTAINS(errorOf(write("r3.json", surface("\"reflectance\": 0.5,\n\"emitted_radiosity\": 1e999, " + tri))),
                    "r3.json:3: bad JSON value: number overflow");
    EXPECT_CONTAINS(errorOf(write("r4.json", surface("\"reflectance\": 0.5,\n\"polygons\": [\n"
                                                    "[[0,0,0],[1,0,0],[2,0,0]] ]"))),
                    "r4.json:4: face has zero area");
    EXPECT_CONTAINS(errorOf(write("r5.json", surface("\"reflectance\": 0.5,\n\"polygons\": [\n"
                                                    "[[0,0,0],[1,0],[2,0,0]] ]"))),
                    "r5.json:4:");
    EXPECT_CONTAINS(errorOf(write("r6.json", surface(tri))), "r6.json:2: surfaces[0] needs \"reflectance\"");
    EXPECT_CONTAINS(errorOf(write("r7.json", "{ \"description\": \"only words\" }")),
                    "r7.json: the scene needs");
    EXPECT_CONTAINS(errorOf(write("r8.json", "[1, 2]")), "r8.json:1: a scene file must hold one JSON object");
    EXPECT_CONTAINS(errorOf(write("r9.json", "{\n\"obj\": \"missing.obj\" }")),
                    "r9.json:2: cannot open OBJ file 'missing.obj'");
    EXPECT_CONTAINS(errorOf(write("r10.json", std::string("{ \"surfaces\": [") + kGoodSurface + ", " +
                                                  kGoodSurface + "] }")),
                    "surface name \"a\" is used twice");
}

TEST_F(SceneLoaderFiles, JsonCameraAndPipeline) {
    const std::string path = write("full.json", std::string("{\n") +
        "  \"description\": \"test\",\n"
        "  \"surfaces\": [" + kGoodSurface + "],\n"
        "  \"camera\": { \"position\": [1, 2, 3], \"look_at\": [1, 2, 4] },\n"
        "  \"pipeline\": {\n"
        "    \"mesher\": { \"kernel\": \"uniform\", \"max_edge\": 0.05, \"adaptive\": true,"
        " \"order\": \"hilbert\", \"levels\": 3 },\n"
        "    \"solver\": \"jacobi:tolerance=1e-6,max_iterations=100\"\n"
        "  }\n}\n");
    const Scene s = rad::loadScene(path);
    ASSERT_TRUE(s.camera.has_value());
    EXPECT_EQ(s.camera->position, Vec3(1, 2, 3));
    EXPECT_EQ(s.camera->look_at, Vec3(1, 2, 4));
    EXPECT_EQ(s.camera->up, Vec3(0, 1, 0));
    EXPECT_DOUBLE_EQ(s.camera->vertical_fov_degrees, rad::Camera{}.vertical_fov_degrees);
    EXPECT_EQ(s.pipeline.mesher.value_or(""), "uniform:max_edge=0.05,adaptive=true,order=hilbert,levels=3");
    EXPECT_EQ(s.pipeline.solver.value_or(""), "jacobi:tolerance=1e-6,max_iterations=100");
    EXPECT_FALSE(s.pipeline.form_factors.has_value());

    auto withPipeline = [&](const std::string& name, const std::string& pipeline) {
        return write(name, std::string("{ \"surfaces\": [") + kGoodSurface + "],\n \"pipeline\": {\n" +
                               pipeline + " } }");
    };
    EXPECT_CONTAINS(errorOf(withPipeline("p1.json", "\"solver\": \"jacobi:tolerance\"")),
                    "p1.json:3: pipeline.solver \"jacobi:tolerance\" is not of the form");
    EXPECT_CONTAINS(errorOf(withPipeline("p2.json", "\"mesher\": { \"max_edge\": 1 }")),
                    "p2.json:3: pipeline.mesher needs \"kernel\"");
    EXPECT_CONTAINS(errorOf(withPipeline("p3.json", "\"mesher\": { \"kernel\": \"u\",\n \"x\": [1] }")),
                    "p3.json:4: pipeline.mesher.x must be a number, a boolean or one word");
    EXPECT_CONTAINS(errorOf(withPipeline("p4.json", "\"renderer\": \"x\"")),
                    "p4.json:3: unknown key \"renderer\" in pipeline; valid keys: mesher, form_factors, solver");
    EXPECT_CONTAINS(errorOf(write("c1.json", std::string("{ \"surfaces\": [") + kGoodSurface +
                                                 "],\n \"camera\": { \"position\": [0,0,0],\n"
                                                 " \"look_at\": [0,1,0] } }")),
                    "c1.json:2: camera.up must not be zero or parallel");
    EXPECT_CONTAINS(errorOf(write("c2.json", std::string("{ \"surfaces\": [") + kGoodSurface +
                                                 "],\n \"camera\": { \"position\": [0,0],\n"
                                                 " \"look_at\": [0,1,0] } }")),
                    "c2.json:2: camera.position must be an array of three numbers");
}

TEST_F(SceneLoaderFiles, JsonReferencingObjKeepsObjLines) {
    write("room.obj", std::string("g floor\n") + kSquareObj + "f 1 2 3 4\n");
    const Scene s = rad::loadScene(write("room.json", "{ \"obj\": \"room.obj\" }"));
    EXPECT_EQ(s.name, "room");
    ASSERT_EQ(s.polygons.size(), 1u);
    EXPECT_CONTAINS(s.polygons[0].where.file, "room.obj");
    EXPECT_EQ(s.polygons[0].where.line, 6);
    EXPECT_EQ(s.surfaces[0].name, "floor");
    // An error inside the OBJ names the OBJ's line.
    write("bad.obj", std::string(kSquareObj) + "f 1 2\n");
    EXPECT_CONTAINS(errorOf(write("bad.json", "{ \"obj\": \"bad.obj\" }")), "bad.obj:5:");
}

// An OBJ model lit from the scene file: "obj" with extra "surfaces" (a lamp) and
// "materials" overrides by MTL name.
const char* kTwoMaterialObj =
    "mtllib room.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    "v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "g floor\nusemtl White\nf 1 2 3 4\n"
    "g wall\nusemtl Red\nf 5 6 7 8\n"
    "g back\nusemtl Red\nf 1 4 8 5\n";
const char* kTwoMaterialMtl =
    "newmtl White\nKd 0.7 0.7 0.7\nKs 0.5 0.5 0.5\n"
    "newmtl Red\nKd 0.6 0.1 0.1\n";
const char* kLamp =
    R"({ "name": "lamp", "reflectance": 0, "emitted_radiance": [2, 1, 0.5],
       "polygons": [ [[0.25, 0.5, 0.25], [0.75, 0.5, 0.25], [0.75, 0.5, 0.75]] ] })";

TEST_F(SceneLoaderFiles, JsonObjWithLightAndMaterials) {
    write("room.obj", kTwoMaterialObj);
    write("room.mtl", kTwoMaterialMtl);
    const std::string json = write("lit.json", std::string("{ \"obj\": \"room.obj\",\n") +
                                                   "  \"materials\": { \"Red\": { \"reflectance\": [0.2, 0.3, 0.4],\n"
                                                   "                              \"emitted_radiosity\": 0.25 } },\n" +
                                                   "  \"surfaces\": [\n" + kLamp + "] }\n");
    const Scene s = rad::loadScene(json);
    ASSERT_EQ(s.surfaces.size(), 4u);  // floor, wall, back from the OBJ, then the lamp
    EXPECT_EQ(s.surfaces[3].name, "lamp");
    ASSERT_EQ(s.polygons.size(), 4u);
    EXPECT_EQ(s.polygons[3].surface, 3);
    EXPECT_CONTAINS(s.polygons[3].where.file, "lit.json");  // the lamp's own file and line
    EXPECT_EQ(s.polygons[3].where.line, 6);
    EXPECT_CONTAINS(s.polygons[0].where.file, "room.obj");
    expectRgb(s.surfaces[3].emitted_radiosity, Rgb(2 * kPi, kPi, 0.5 * kPi));  // B_e = pi L_e
    // White keeps its Kd and no emission; both Red surfaces take the override.
    expectRgb(s.surfaces[size_t(surfaceId(s, "floor"))].reflectance, Rgb(0.7));
    expectRgb(s.surfaces[size_t(surfaceId(s, "floor"))].emitted_radiosity, Rgb(0.0));
    for (const char* red : {"wall", "back"}) {
        expectRgb(s.surfaces[size_t(surfaceId(s, red))].reflectance, Rgb(0.2, 0.3, 0.4));
        expectRgb(s.surfaces[size_t(surfaceId(s, red))].emitted_radiosity, Rgb(0.25));
    }
    // Materials alone (no extra surface) change only what they name.
    const Scene m = rad::loadScene(
        write("m.json", R"({ "obj": "room.obj", "materials": { "White": { "emitted_radiance": 1 } } })"));
    ASSERT_EQ(m.surfaces.size(), 3u);
    expectRgb(m.surfaces[size_t(surfaceId(m, "floor"))].reflectance, Rgb(0.7));
    expectRgb(m.surfaces[size_t(surfaceId(m, "floor"))].emitted_radiosity, Rgb(kPi));
    expectRgb(m.surfaces[size_t(surfaceId(m, "wall"))].reflectance, Rgb(0.6, 0.1, 0.1));
}

TEST_F(SceneLoaderFiles, JsonObjWithLightAndMaterialsErrors) {
    write("room.obj", kTwoMaterialObj);
    write("room.mtl", kTwoMaterialMtl);
    auto scene = [](const std::string& materials) {
        return std::string("{ \"obj\": \"room.obj\",\n  \"materials\": {\n") + materials + " } }";
    };
    EXPECT_CONTAINS(errorOf(write("e1.json", scene("\"Blue\": { \"reflectance\": 0.5 }"))),
                    "e1.json:3: materials: the OBJ file has no material \"Blue\"; its materials: Red, White");
    EXPECT_CONTAINS(errorOf(write("e2.json", scene("\"Red\": {\n \"Kd\": 0.5 }"))),
                    "e2.json:4: unknown key \"Kd\" in a material; valid keys: reflectance, emitted_radiance, "
                    "emitted_radiosity");
    EXPECT_CONTAINS(errorOf(write("e3.json", scene("\"Red\": {\n \"reflectance\": [0.5, 1.5, 0] }"))),
                    "e3.json:4: material \"Red\": green reflectance 1.5 is outside [0, 1]");
    EXPECT_CONTAINS(errorOf(write("e4.json", scene("\"Red\": {\n \"emitted_radiance\": 1,\n \"emitted_radiosity\": 1 }"))),
                    "e4.json:5: material \"Red\": give emitted_radiance (L_e) or emitted_radiosity");
    EXPECT_CONTAINS(errorOf(write("e5.json", scene("\"Red\": {}"))), "e5.json:3: material \"Red\" changes nothing");
    EXPECT_CONTAINS(errorOf(write("e6.json", scene("\"Red\": {\n \"emitted_radiosity\": -0.5 }"))),
                    "e6.json:4: material \"Red\": red emitted_radiosity -0.5 is negative");
    EXPECT_CONTAINS(errorOf(write("e7.json", "{ \"obj\": \"room.obj\",\n  \"materials\": [] }")),
                    "e7.json:2: materials must be an object");
    // "materials" needs an OBJ file.
    EXPECT_CONTAINS(errorOf(write("e8.json", std::string("{ \"surfaces\": [") + kGoodSurface +
                                                 "],\n \"materials\": {} }")),
                    "e8.json:2: \"materials\" overrides the materials of an OBJ file");
    // A surface added in the file may not take a name the OBJ file uses.
    EXPECT_CONTAINS(errorOf(write("e9.json", "{ \"obj\": \"room.obj\", \"surfaces\": [\n"
                                             "{ \"name\": \"wall\", \"reflectance\": 0.5,\n"
                                             "  \"polygons\": [ [[0,0,0],[1,0,0],[0,1,0]] ] } ] }")),
                    "e9.json:2: surface name \"wall\" is used twice (the OBJ file has a surface of that name)");
}

// ---- OBJ files as exported (tests/real_obj/, issue 14 point 6) ------------------------------

std::string realObj(const std::string& file) { return std::string(RAD_SOURCE_DIR) + "/tests/real_obj/" + file; }

// The surface names of a scene's polygons, in order, and the line each came from.
std::vector<std::pair<std::string, int>> surfacesAndLines(const Scene& s) {
    std::vector<std::pair<std::string, int>> out;
    for (const auto& p : s.polygons) out.emplace_back(s.surfaces[std::size_t(p.surface)].name, p.where.line);
    return out;
}

using SurfaceLines = std::vector<std::pair<std::string, int>>;

TEST(RealObj, NegativeIndices) {
    const Scene s = rad::loadScene(realObj("negative_indices.obj"));
    EXPECT_EQ(surfacesAndLines(s), (SurfaceLines{{"quad", 14}, {"triangle", 19}, {"triangle", 20}}));
    EXPECT_EQ(s.polygons[0].vertices, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
    EXPECT_EQ(s.polygons[1].vertices, (std::vector<Vec3>{{0, 0, 1}, {1, 0, 1}, {0, 1, 1}}));
    // "f 1 -2 4" after 7 vertices: 1, 6, 4.
    EXPECT_EQ(s.polygons[2].vertices, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 1}, {0, 1, 0}}));
    expectRgb(s.surfaces[0].reflectance, Rgb(0.6, 0.1, 0.1));
    EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
}

TEST(RealObj, FacesBeforeTheirGroup) {
    const Scene s = rad::loadScene(realObj("faces_before_group.obj"));
    EXPECT_EQ(surfacesAndLines(s), (SurfaceLines{{"default", 7}, {"Thing", 9}, {"panel", 11}, {"Thing", 13}}));
    EXPECT_EQ(s.surfaces.size(), 3u);  // the trailing group without faces makes none
    EXPECT_TRUE(s.warnings.empty());
}

TEST(RealObj, ObjectGroupAndSmoothingInAnyOrder) {
    const Scene s = rad::loadScene(realObj("o_g_s_order.obj"));
    EXPECT_EQ(surfacesAndLines(s), (SurfaceLines{{"Obj", 10}, {"second", 14}, {"third", 17}, {"Obj3", 20}}));
    EXPECT_TRUE(s.warnings.empty());
}

TEST(RealObj, TabsAndCrlfReadAsSpacesAndNewlines) {
    for (const char* file : {"tabs.obj", "crlf.obj"}) {
        SCOPED_TRACE(file);
        const Scene s = rad::loadScene(realObj(file));
        ASSERT_EQ(s.polygons.size(), 1u);
        EXPECT_EQ(s.polygons[0].vertices, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
        EXPECT_EQ(s.polygons[0].where.line, 8);
        ASSERT_EQ(s.surfaces.size(), 1u);
        EXPECT_EQ(s.surfaces[0].name, std::string(file) == "tabs.obj" ? "wall" : "floor");
        expectRgb(s.surfaces[0].reflectance, Rgb(0.6, 0.1, 0.1));
        EXPECT_TRUE(s.warnings.empty());
    }
}

TEST(RealObj, BackslashContinuesALine) {
    const Scene s = rad::loadScene(realObj("continuations.obj"));
    // The face of lines 9-11 is numbered by its first line; the next face is line 12.
    EXPECT_EQ(surfacesAndLines(s), (SurfaceLines{{"long", 9}, {"long", 12}}));
    EXPECT_EQ(s.polygons[0].vertices, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
    EXPECT_TRUE(s.warnings.empty());
}

TEST(RealObj, SeveralMaterialLibraries) {
    const Scene s = rad::loadScene(realObj("several_mtllib.obj"));
    ASSERT_EQ(s.surfaces.size(), 3u);
    EXPECT_EQ(s.surfaces[0].name, "one");
    expectRgb(s.surfaces[0].reflectance, Rgb(0.6, 0.1, 0.1));  // a.mtl
    expectRgb(s.surfaces[1].reflectance, Rgb(0.1, 0.6, 0.1));  // b.mtl, the same line
    expectRgb(s.surfaces[2].reflectance, Rgb(0.1, 0.1, 0.6));  // c.mtl, a line of its own
    expectRgb(s.surfaces[2].emitted_radiosity, Rgb(kPi));
    EXPECT_TRUE(s.warnings.empty());
}

TEST(RealObj, LinesAndPointsIgnoredWithOneWarning) {
    const Scene s = rad::loadScene(realObj("lines_and_points.obj"));
    EXPECT_EQ(surfacesAndLines(s), (SurfaceLines{{"face", 10}}));
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_CONTAINS(s.warnings[0], "lines_and_points.obj:6: 4 line/point element(s) (l, p) ignored");
}

TEST(RealObj, VertexColoursIgnoredWithOneWarning) {
    const Scene s = rad::loadScene(realObj("vertex_colours.obj"));
    ASSERT_EQ(s.polygons.size(), 1u);
    EXPECT_EQ(s.polygons[0].vertices, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
    expectRgb(s.surfaces[0].reflectance, Rgb(0.6, 0.1, 0.1));  // the material's, not the vertices'
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_CONTAINS(s.warnings[0], "vertex_colours.obj:2: 4 vertex colour(s)");
}

TEST(RealObj, AMissingLibraryOfSeveralIsNamed) {
    const std::string dir = std::string(::testing::TempDir()) + "rad_real_obj_" + std::to_string(::getpid());
    std::filesystem::create_directories(dir);
    std::ofstream(dir + "/a.mtl") << "newmtl red\nKd 0.5 0.5 0.5\n";
    std::ofstream(dir + "/m.obj") << "v 0 0 0\nmtllib a.mtl gone.mtl\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
    try {
        rad::loadScene(dir + "/m.obj");
        ADD_FAILURE() << "no error";
    } catch (const rad::UserError& e) {
        EXPECT_CONTAINS(e.what(), "m.obj:2: cannot open material library 'gone.mtl'");
    }
    std::filesystem::remove_all(dir);
}

// ---- Materials made for other renderers (issue 14, point 5) ----------------------------------

TEST(RealObj, WhatRadiosityIgnoresIsReportedOncePerMaterial) {
    const Scene s = rad::loadScene(realObj("other_renderers.obj"));
    ASSERT_EQ(s.surfaces.size(), 5u);
    expectRgb(s.surfaces[0].reflectance, Rgb(0.8, 0.1, 0.1));  // Kd is all that is used
    expectRgb(s.surfaces[2].reflectance, Rgb(0.0));
    const std::string mtl = "other_renderers.mtl:";
    ASSERT_EQ(s.warnings.size(), 4u);  // plastic (used twice), glass, mirror twice; matte none
    EXPECT_CONTAINS(s.warnings[0], mtl + "2: material 'plastic': radiosity simulates diffuse reflection only; ignored: "
                                         "Ks 0.500000 0.500000 0.500000 (specular colour), Ns 250.000000 (specular exponent)");
    EXPECT_EQ(s.warnings[0].find("illum"), std::string::npos);  // illum 2, d 1: nothing to ignore
    EXPECT_EQ(s.warnings[0].find("Ni"), std::string::npos);     // opaque: no refraction
    EXPECT_CONTAINS(s.warnings[1], mtl + "12: material 'glass': radiosity simulates diffuse reflection only; ignored: "
                                         "d 0.25 (transparency), Tr 0.75 (transparency), Ni 1.5 (refractive index), "
                                         "illum 7 (reflection/refraction model)");
    EXPECT_CONTAINS(s.warnings[2], mtl + "20: material 'mirror': radiosity simulates diffuse reflection only; ignored: "
                                         "Ks 0.9 0.9 0.9 (specular colour), Ns 1000 (specular exponent), illum 3");
    EXPECT_CONTAINS(s.warnings[3], mtl + "20: material 'mirror' has Kd 0 0 0 and reflects only specularly (Ks): it will be black");
}

// A TGA file (uncompressed true colour, rows from the top): the simplest image to write by hand.
std::string tga(int width, int height, const std::vector<std::array<int, 3>>& rgb) {
    std::string bytes(18, '\0');
    bytes[2] = 2;  // uncompressed true colour
    bytes[12] = char(width & 255), bytes[13] = char(width >> 8);
    bytes[14] = char(height & 255), bytes[15] = char(height >> 8);
    bytes[16] = 24;    // bits per pixel
    bytes[17] = 0x20;  // origin at the top left
    for (const auto& c : rgb) bytes += {char(c[2]), char(c[1]), char(c[0])};  // B, G, R
    return bytes;
}

double srgb(int value) {  // IEC 61966-2-1, written out here again
    const double c = value / 255.0;
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

rad::Mesh uniformMesh(const Scene& scene, double max_edge) {
    auto mesher = rad::registry<rad::Mesher>().get("uniform", "t").create(
        rad::chooseKernel<rad::Mesher>("uniform:max_edge=" + std::to_string(max_edge), "t").params);
    return mesher->build(scene, rad::RunContext{});
}

class TexturedObj : public SceneLoaderFiles {
protected:
    void SetUp() override {
        SceneLoaderFiles::SetUp();
        // Two texels: left (255, 128, 0), right (0, 0, 255), on a unit square with u = x, v = y.
        write("stripes.tga", tga(2, 1, {{255, 128, 0}, {0, 0, 255}}));
        write("t.mtl", "newmtl painted\nKd 0.5 0.5 0.5\nmap_Kd -s 1 1 1 stripes.tga\n"
                       "newmtl lost\nKd 0.25 0.25 0.25\nmap_Kd missing.tga\n");
        obj_ = write("t.obj", "mtllib t.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                              "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\ng square\nusemtl painted\nf 1/1 2/2 3/3 4/4\n");
    }
    const Rgb left_ = Rgb(srgb(255), srgb(128), srgb(0)), right_ = Rgb(srgb(0), srgb(0), srgb(255));
    std::string obj_;
};

TEST_F(TexturedObj, ElementsTakeKdTimesTheirMeanTexture) {
    const Scene s = rad::loadScene(obj_);
    ASSERT_TRUE(s.surfaces[0].texture);
    EXPECT_EQ(s.surfaces[0].texture->width, 2);
    ASSERT_EQ(s.polygons[0].texcoords.size(), 4u);
    EXPECT_NEAR(srgb(128), 0.2158605, 1e-7);
    // Each element inside one texel: exactly Kd times that texel.
    const rad::Mesh half = uniformMesh(s, 0.5);
    ASSERT_EQ(half.size(), 4u);
    for (const rad::Element& e : half.elements) expectRgb(e.reflectance, 0.5 * (e.centroid.x < 0.5 ? left_ : right_));
    // Thirds: the middle column lies half on each texel; the sampled mean is within 1%.
    const rad::Mesh thirds = uniformMesh(s, 0.34);
    ASSERT_EQ(thirds.size(), 9u);
    for (const rad::Element& e : thirds.elements) {
        const Rgb expected = 0.5 * (e.centroid.x < 0.3 ? left_ : e.centroid.x > 0.7 ? right_ : 0.5 * (left_ + right_));
        expectRgb(e.reflectance, expected, 0.01 * 0.5);
    }
    // The surface's mean over all elements is the texture's mean, whatever the mesh.
    Rgb mean{0.0};
    for (const rad::Element& e : thirds.elements) mean += e.area * e.reflectance;
    expectRgb(mean, 0.5 * 0.5 * (left_ + right_), 1e-3);
    // What is not simulated is said: map_Kd's options.
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_CONTAINS(s.warnings[0], "t.mtl:1: material 'painted'");
    EXPECT_CONTAINS(s.warnings[0], "ignored: map_Kd options -s 1 1 1");
}

TEST_F(TexturedObj, KdAloneWithTexturesFalse) {
    const Scene s = rad::loadScene(write("kd.json", "{ \"obj\": \"t.obj\", \"textures\": false }"));
    EXPECT_FALSE(s.surfaces[0].texture);
    for (const rad::Element& e : uniformMesh(s, 0.5).elements) expectRgb(e.reflectance, Rgb(0.5));
    EXPECT_CONTAINS(errorOf(write("kd2.json", "{ \"obj\": \"t.obj\",\n \"textures\": \"no\" }")),
                    "kd2.json:2: textures must be true or false");
}

TEST_F(TexturedObj, AnUnreadableTextureLeavesKdWithAWarning) {
    const Scene s = rad::loadScene(write("lost.obj", "mtllib t.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n"
                                                     "usemtl lost\nf 1/1 2/1 3/1\n"));
    EXPECT_FALSE(s.surfaces[0].texture);
    for (const rad::Element& e : uniformMesh(s, 0.5).elements) expectRgb(e.reflectance, Rgb(0.25));
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_CONTAINS(s.warnings[0], "t.mtl:6: map_Kd:");
    EXPECT_CONTAINS(s.warnings[0], "missing.tga: cannot open file");
    EXPECT_CONTAINS(s.warnings[0], "using Kd alone");
}

// ---- Units (issue 14, point 2) -------------------------------------------------------------

TEST_F(SceneLoaderFiles, UnitsAreDeclaredAndChecked) {
    write("room.obj", std::string(kSquareObj) + "f 1 2 3 4\n");
    EXPECT_EQ(rad::loadScene(write("mm.json", "{ \"obj\": \"room.obj\", \"units\": \"mm\" }")).units, "mm");
    EXPECT_EQ(rad::loadScene(write("none.json", "{ \"obj\": \"room.obj\" }")).units, "");
    EXPECT_CONTAINS(errorOf(write("bad.json", "{ \"obj\": \"room.obj\",\n \"units\": \"furlong\" }")),
                    "bad.json:2: units \"furlong\" is not one of m, cm, mm, in, ft");
    EXPECT_DOUBLE_EQ(rad::metresPerUnit("mm"), 1e-3);
    EXPECT_DOUBLE_EQ(rad::metresPerUnit("in"), 0.0254);
    EXPECT_DOUBLE_EQ(rad::metresPerUnit("ft"), 12 * 0.0254);
    EXPECT_EQ(rad::metresPerUnit("yd"), 0.0);
}

}  // namespace
