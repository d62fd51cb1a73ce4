// Real scenes (issue 14, points 3 and 4): the Blender exports of the teapot and Lucy boxes,
// lit from their scene files, load with the light and the MTL's materials; `radiosity info`
// on them finishes within a time limit that the cubic occlusion analysis (about 3 minutes
// for the teapot box, most of an hour for Lucy's) cannot meet; the corpus files of the new
// JSON keys ("obj" with "surfaces", "materials") are refused through the real command with
// one line naming the file and line.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/geometry.h"
#include "core/occlusion.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace fs = std::filesystem;

namespace rad {
namespace {

const std::string kRadiosity = std::string(RAD_BINARY_DIR) + "/bin/radiosity";
const fs::path kScenes = fs::path(RAD_SOURCE_DIR) / "scenes";
const fs::path kCorpus = fs::path(RAD_SOURCE_DIR) / "tests" / "bad_inputs";
constexpr double kPi = 3.14159265358979323846;

std::string slurp(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

struct CommandResult {
    int status = -1;
    std::string out, err;
    double seconds = 0.0;
};

// Runs `radiosity ARGUMENTS`, killed after `limit_s` seconds (status 124 then).
CommandResult radiosity(const std::string& arguments, int limit_s) {
    const fs::path logs = fs::temp_directory_path() / ("rad_real_scenes_" + std::to_string(::getpid()));
    fs::create_directories(logs);
    const std::string command = "timeout " + std::to_string(limit_s) + " " + kRadiosity + " " + arguments + " >" +
                                (logs / "stdout").string() + " 2>" + (logs / "stderr").string();
    const auto start = std::chrono::steady_clock::now();
    const int raw = std::system(command.c_str());
    CommandResult r;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = slurp(logs / "stdout");
    r.err = slurp(logs / "stderr");
    fs::remove_all(logs);
    return r;
}

// Faces ("f" lines) of an OBJ file, counted by hand.
std::size_t facesIn(const fs::path& obj) {
    std::ifstream in(obj);
    std::size_t faces = 0;
    for (std::string line; std::getline(in, line);) faces += line.rfind("f ", 0) == 0;
    return faces;
}

struct RealScene {
    const char* name;
    const char* obj;
    const char* statue_material;
    int info_limit_s;  // the cubic analysis took ~174 s (teapot) and most of an hour (Lucy)
};
const RealScene kRealScenes[] = {{"teapot_box", "CornellBox-Teapot.obj", "TeapotMaterial", 60},
                                 {"lucy_box", "CornellBox-Lucy.obj", "LucyMaterial", 90}};

TEST(RealScenes, LoadWithTheLightAddedInTheSceneFile) {
    for (const RealScene& real : kRealScenes) {
        SCOPED_TRACE(real.name);
        const fs::path folder = kScenes / real.name;
        EXPECT_TRUE(fs::exists(folder / "LICENSE"));  // MIT: the licence stays beside the files
        const Scene scene = loadScene((folder / (std::string(real.name) + ".json")).string());
        // The OBJ's four box surfaces and the statue, then the light of the scene file.
        ASSERT_EQ(scene.surfaces.size(), 6u);
        const Surface& light = scene.surfaces.back();
        EXPECT_EQ(light.name, "light");
        for (int c = 0; c < 3; ++c) {
            EXPECT_DOUBLE_EQ(light.emitted_radiosity[c], 5.0 * kPi);  // B_e = pi L_e, L_e = 5
            EXPECT_EQ(light.reflectance[c], 0.0);
        }
        // Nothing else emits: the OBJ has no Ke.
        for (std::size_t s = 0; s + 1 < scene.surfaces.size(); ++s)
            EXPECT_EQ(scene.surfaces[s].emitted_radiosity, Rgb(0.0)) << scene.surfaces[s].name;
        // Every face of the OBJ is there (triangles stay one polygon each), plus the light.
        EXPECT_GE(scene.polygons.size(), facesIn(folder / real.obj) + 1);
        double light_area = 0.0;
        Vec3 light_normal(0.0);
        for (const InputPolygon& p : scene.polygons)
            if (p.surface == int(scene.surfaces.size()) - 1) {
                light_area += polygonArea(p.vertices);
                light_normal = polygonUnitNormal(p.vertices);
            }
        EXPECT_NEAR(light_area, 0.36, 1e-12);  // 0.6 x 0.6
        EXPECT_NEAR(light_normal.y, -1.0, 1e-12);  // facing down, into the box
        EXPECT_TRUE(scene.camera.has_value());
    }
}

// Sanitizer builds run this code several times slower: their limits are widened by this factor,
// still far below what the cubic analysis would take there.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr double kSanitizerSlowdown = 4.0;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr double kSanitizerSlowdown = 4.0;
#else
constexpr double kSanitizerSlowdown = 1.0;
#endif
#else
constexpr double kSanitizerSlowdown = 1.0;
#endif

// The analysis must scale: `radiosity info` runs it (the effects decision) and is killed,
// and fails here, if it takes longer than the limit.
TEST(RealScenes, InfoFinishesWithinTheTimeLimit) {
    if (kSanitizerSlowdown > 1.0) GTEST_SKIP() << "time limits are the release build's (the teapot's info takes minutes under ASan)";
    for (const RealScene& real : kRealScenes) {
        SCOPED_TRACE(real.name);
        const fs::path scene = kScenes / real.name / (std::string(real.name) + ".json");
        const int limit_s = int(real.info_limit_s * kSanitizerSlowdown);
        const CommandResult r = radiosity("info " + scene.string(), limit_s);
        ASSERT_NE(r.status, 124) << "radiosity info took over " << limit_s << " s: the occlusion analysis "
                                 << "has gone back to testing every polygon against every pair";
        EXPECT_EQ(r.status, 0) << r.err;
        EXPECT_NE(r.out.find("light"), std::string::npos) << r.out;
        std::cout << "[ info     ] " << real.name << ": radiosity info " << r.seconds << " s\n";
    }
}

// The teapot box's analysis on its input polygons, within a time limit the cubic analysis
// (~174 s) cannot meet; that it is exact is test_occlusion.cpp's check against the
// reference. Here: some pairs are possibly blocked, not all.
TEST(RealScenes, TeapotOcclusionIsFastAndFindsTheTeapot) {
    if (kSanitizerSlowdown > 1.0) GTEST_SKIP() << "time limits are the release build's";
    const Scene scene = loadScene((kScenes / "teapot_box" / "teapot_box.json").string());
    auto driver = test::makeDriver(scene, "none", "exact", "southwell");
    const Mesh& mesh = driver->mesh();
    const auto start = std::chrono::steady_clock::now();
    const OcclusionSummary summary = analyseOcclusion(mesh);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(seconds, 30.0 * kSanitizerSlowdown);  // the cubic analysis: ~174 s (release)
    EXPECT_GT(summary.possibly_blocked, 0u);
    EXPECT_LT(summary.possibly_blocked, summary.facing_pairs);
    std::cout << "[ info     ] teapot occlusion " << seconds << " s, " << summary.possibly_blocked << " of "
              << summary.facing_pairs << " facing pairs possibly blocked\n";
}

// ---- The bad-input corpus for the new keys, through the real command ----------------------

void expectRefused(const std::string& file, int line, const std::vector<std::string>& parts) {
    SCOPED_TRACE(file);
    const fs::path out = fs::temp_directory_path() / ("rad_real_scenes_out_" + std::to_string(::getpid()));
    const CommandResult r = radiosity("solve " + (kCorpus / file).string() + " --out " + out.string(), 60);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "stderr must be one line:\n" << r.err;
    EXPECT_NE(r.err.find("/" + file + ":" + std::to_string(line) + ":"), std::string::npos) << r.err;
    for (const std::string& part : parts) EXPECT_NE(r.err.find(part), std::string::npos) << "no '" << part << "' in: " << r.err;
    EXPECT_FALSE(fs::exists(out));
}

TEST(RealScenes, BadInputsForTheNewKeys) {
    expectRefused("json_materials_unknown_name.json", 4,
                  {"no material \"whte\"", "its materials: lamp, white"});
    expectRefused("json_materials_unknown_key.json", 5,
                  {"unknown key \"Kd\" in a material", "valid keys: reflectance, emitted_radiance, emitted_radiosity"});
    expectRefused("json_materials_reflectance_above_one.json", 5,
                  {"material \"white\": blue reflectance 1.25 is outside [0, 1]"});
    expectRefused("json_materials_both_emissions.json", 5, {"material \"lamp\"", "not both"});
    expectRefused("json_materials_emission_negative.json", 4,
                  {"material \"white\": green emitted_radiosity -0.5 is negative"});
    expectRefused("json_materials_empty_override.json", 4, {"material \"white\" changes nothing"});
    expectRefused("json_materials_not_object.json", 3, {"materials must be an object", "not an array"});
    expectRefused("json_materials_without_obj.json", 6, {"\"materials\" overrides the materials of an OBJ file"});
    expectRefused("json_obj_surface_name_clash.json", 4,
                  {"surface name \"floor\" is used twice", "the OBJ file has a surface of that name"});
    expectRefused("json_obj_light_zero_area.json", 5, {"zero area"});
}

// The corpus's valid OBJ, lit and recoloured from a scene file written here.
TEST(RealScenes, ObjLitFromTheSceneFileSolves) {
    const fs::path dir = fs::temp_directory_path() / ("rad_real_scenes_lit_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    fs::copy_file(kCorpus / "good_room.obj", dir / "good_room.obj");
    fs::copy_file(kCorpus / "good.mtl", dir / "good.mtl");
    // A unit floor (Kd 0.5, overridden to 0.25) and, 1 above it, a unit light facing down:
    // parallel unit squares at distance 1, F = 0.1998248957 (scenes/README.md); with the
    // light black, B_floor = rho F B_light.
    std::ofstream(dir / "lit.json") << R"({ "obj": "good_room.obj",
  "materials": { "white": { "reflectance": 0.25 } },
  "surfaces": [ { "name": "light", "reflectance": 0, "emitted_radiosity": 1,
                  "polygons": [ [[0,1,0],[1,1,0],[1,1,1],[0,1,1]] ] } ] })";
    const Scene scene = loadScene((dir / "lit.json").string());
    auto driver = test::makeDriver(scene, "none", "exact", "direct");
    driver->solve();
    const Mesh& mesh = driver->mesh();
    const auto& b = driver->latest()->radiosity;
    ASSERT_EQ(b.size(), 2u);
    for (std::size_t i = 0; i < b.size(); ++i) {
        const bool is_light = scene.surfaces[std::size_t(mesh.elements[i].surface)].name == "light";
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(b[i][c], is_light ? 1.0 : 0.25 * 0.1998248957, 1e-6) << i;
    }
    fs::remove_all(dir);
}

// ---- Defaults that fit any scene (issue 14, point 2) ----------------------------------------

// The Cornell box in metres and in millimetres (scenes/cornell_box_mm/, every vertex times
// 1000), meshed by the uniform mesher's default: the same elements up to scale, so the same
// radiosity (it does not depend on the unit of length). The fixed default max_edge of 0.1
// units asked the millimetre box for hundreds of millions of elements.
TEST(RealScenes, TheDefaultMeshFollowsTheSceneInMetresAndMillimetres) {
    const Scene metres = loadScene((kScenes / "cornell_box" / "cornell_box.json").string());
    const Scene millimetres = loadScene((kScenes / "cornell_box_mm" / "cornell_box_mm.json").string());
    EXPECT_EQ(millimetres.units, "mm");
    EXPECT_DOUBLE_EQ(metresPerUnit(millimetres.units), 1e-3);
    ASSERT_EQ(metres.polygons.size(), millimetres.polygons.size());
    auto m = test::makeDriver(metres, "uniform", "hemicube", "southwell:tolerance=1e-7");
    auto mm = test::makeDriver(millimetres, "uniform", "hemicube", "southwell:tolerance=1e-7");
    ASSERT_EQ(m->mesh().size(), mm->mesh().size());
    EXPECT_LE(m->mesh().size(), 2000u);  // the default target
    EXPECT_GE(m->mesh().size(), 1000u);
    for (std::size_t i = 0; i < m->mesh().size(); ++i)
        EXPECT_NEAR(mm->mesh().elements[i].area, 1e6 * m->mesh().elements[i].area, 1e-6 * mm->mesh().elements[i].area)
            << i;
    m->solve();
    mm->solve();
    // Area-weighted mean radiosity of each surface, the same to the solver's tolerance.
    std::vector<Rgb> sum_m(metres.surfaces.size(), Rgb(0.0)), sum_mm(metres.surfaces.size(), Rgb(0.0));
    for (std::size_t i = 0; i < m->mesh().size(); ++i) {
        const auto s = std::size_t(m->mesh().elements[i].surface);
        sum_m[s] += m->mesh().elements[i].area * m->latest()->radiosity[i];
        sum_mm[s] += 1e-6 * mm->mesh().elements[i].area * mm->latest()->radiosity[i];
    }
    for (std::size_t s = 0; s < sum_m.size(); ++s)
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(sum_mm[s][c], sum_m[s][c], 1e-5 * std::abs(sum_m[s][c]) + 1e-12) << metres.surfaces[s].name;
    // And the command a new user types: `radiosity info` with the defaults, at once.
    const CommandResult r = radiosity("info " + (kScenes / "cornell_box_mm" / "cornell_box_mm.json").string(), 60);
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_LT(r.seconds, 30.0 * kSanitizerSlowdown);
}

}  // namespace
}  // namespace rad
