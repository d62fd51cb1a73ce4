// The display stage (core/display.h): every registered display on the furnace (B = E / (1 - rho)
// everywhere, so any display must show exactly that), determinism across threads, flat and
// gouraud against values worked out by hand, final gathering's direct and indirect halves on
// the furnace, the test (final gathering from a coarse solution beats Gouraud display
// of a finer one at the Cornell box's reference probes), and `radiosity render` end to end.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

#include "accuracy/error_measure.h"
#include "accuracy/reference.h"
#include "core/display.h"
#include "core/driver.h"
#include "core/random.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace fs = std::filesystem;
using namespace rad;

namespace {

const std::string kSource = RAD_SOURCE_DIR;

Mesh meshOf(const std::string& scene_file, const std::string& mesher) {
    auto driver = test::makeDriver(loadScene(kSource + "/" + scene_file), mesher, "exact", "direct");
    return driver->mesh();
}

// n points uniform by area in element i (fan triangles by area, square-root warp): an
// independent sampler, not the kernels' ElementSampler.
std::vector<Vec3> pointsIn(const Mesh& mesh, std::size_t i, int n, Rng& rng) {
    const std::vector<Vec3> v = mesh.polygon(i);
    std::vector<double> cdf;
    double total = 0.0;
    for (std::size_t k = 1; k + 1 < v.size(); ++k) cdf.push_back(total += 0.5 * glm::length(glm::cross(v[k] - v[0], v[k + 1] - v[0])));
    std::vector<Vec3> out;
    for (int s = 0; s < n; ++s) {
        const double pick = rng.uniform() * total;
        std::size_t k = 0;
        while (k + 1 < cdf.size() && pick > cdf[k]) ++k;
        const double a = std::sqrt(rng.uniform()), b = rng.uniform();
        out.push_back(v[0] + (v[k + 1] - v[0]) * (a * (1.0 - b)) + (v[k + 2] - v[0]) * (a * b));
    }
    return out;
}

// Distance of a point on a face of the unit cube from the nearest edge of that face: of its three
// coordinates' distances to {0, 1}, the smallest is the face's own (0), the second the edge's.
double edgeDistance(const Vec3& p) {
    double d[3];
    for (int c = 0; c < 3; ++c) d[c] = std::min(std::abs(p[c]), std::abs(1.0 - p[c]));
    std::sort(d, d + 3);
    return d[1];
}

// Points of the furnace at least 0.1 from the cube's edges. Nearer an edge the direct light's
// estimator (area sampling, cos cos / (pi r^2) ~ 1 / r^2 across the edge) has a variance that
// grows like 1 / distance^2, infinite over points up to the edge: there a sample mean and its
// standard error are both unreliable (the rare large weights are usually missing), as for the
// Monte Carlo pairs form factors (test_montecarlo.cpp).
std::vector<std::pair<long, Vec3>> furnacePoints(const Mesh& mesh, int per_element, std::uint64_t seed) {
    std::vector<std::pair<long, Vec3>> out;
    Rng rng(seed, 0);
    for (std::size_t i = 0; i < mesh.size(); ++i)
        for (const Vec3& p : pointsIn(mesh, i, per_element, rng))
            if (edgeDistance(p) >= 0.1) out.emplace_back(long(i), p);
    return out;
}

std::unique_ptr<Display> prepared(const std::string& spec, const Mesh& mesh, const std::vector<Rgb>& b,
                                  std::uint64_t seed = 7) {
    auto display = chooseDisplay(spec, "test").create();
    RunContext context;
    context.seed = seed;
    display->prepare(mesh, b, context);
    return display;
}

class EveryDisplay : public ::testing::TestWithParam<std::string> {};

// Furnace: a closed cube, E = 1 and rho = 0.5 everywhere, so B = E / (1 - rho) = 2 at every point
// (analytic). Deterministic displays must show 2 to rounding; a random one must be within its
// noise: the mean over many points (away from the edges: furnacePoints) within 4 standard errors of 2.
TEST_P(EveryDisplay, ShowsTheFurnaceExactly) {
    const Mesh mesh = meshOf("scenes/furnace_cube/furnace_cube.json", "uniform:max_edge=0.25");
    const std::vector<Rgb> b(mesh.size(), Rgb(2.0));
    auto display = prepared(GetParam(), mesh, b);
    double sum = 0.0, sum2 = 0.0;
    std::size_t n = 0;
    for (const auto& [element, p] : furnacePoints(mesh, 8, 3)) {
        const Rgb v = display->radiosityAt(element, p, n);
        ASSERT_TRUE(std::isfinite(v.r) && std::isfinite(v.g) && std::isfinite(v.b));
        EXPECT_EQ(v.r, v.g);  // grey in, grey out
        sum += v.r, sum2 += v.r * v.r, ++n;
    }
    const double mean = sum / double(n);
    const double standard_error = std::sqrt(std::max(0.0, sum2 / double(n) - mean * mean) / double(n));
    std::printf("%s: furnace mean %.6f over %zu points, standard error %.2g (exact 2)\n", GetParam().c_str(), mean, n,
                standard_error);
    EXPECT_NEAR(mean, 2.0, 4.0 * standard_error + 1e-12);
}

// Same seed and key, same value, whichever thread computes it (1 thread against 2).
TEST_P(EveryDisplay, SameSeedSameValuesOnAnyThreadCount) {
    const Mesh mesh = meshOf("scenes/cornell_box/cornell_box.json", "uniform:max_edge=0.2");
    std::vector<Rgb> b(mesh.size());
    Rng values(11, 0);
    for (std::size_t i = 0; i < mesh.size(); ++i)
        b[i] = mesh.elements[i].emission + Rgb(values.uniform(), values.uniform(), values.uniform());
    auto display = prepared(GetParam(), mesh, b);
    std::vector<std::pair<long, Vec3>> points;
    Rng rng(5, 0);
    for (std::size_t i = 0; i < mesh.size(); i += 2)
        for (const Vec3& p : pointsIn(mesh, i, 2, rng)) points.emplace_back(long(i), p);
    auto evaluate = [&](int threads) {
        std::vector<Rgb> out(points.size());
        tbb::task_arena arena(threads);
        arena.execute([&] {
            tbb::parallel_for(std::size_t(0), points.size(),
                              [&](std::size_t k) { out[k] = display->radiosityAt(points[k].first, points[k].second, k); });
        });
        return out;
    };
    const std::vector<Rgb> one = evaluate(1), two = evaluate(2);
    for (std::size_t k = 0; k < points.size(); ++k) ASSERT_EQ(one[k], two[k]) << k;
    auto again = prepared(GetParam(), mesh, b);  // a second instance with the same seed
    for (std::size_t k = 0; k < points.size(); k += 7)
        EXPECT_EQ(again->radiosityAt(points[k].first, points[k].second, k), one[k]) << k;
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryDisplay, ::testing::ValuesIn(registry<Display>().names()),
                         [](const auto& info) { return info.param; });

TEST(Display, RegistryHasTheThreeDisplaysAndTheReference) {
    for (const char* name : {"flat", "gouraud", "final_gather"}) EXPECT_NE(registry<Display>().find(name), nullptr) << name;
    EXPECT_NE(registry<Display>().find(Display::kReference), nullptr);
    EXPECT_THROW(chooseDisplay("phong", "--display"), UserError);
    EXPECT_THROW(chooseDisplay("final_gather:samples=0", "--display"), UserError);
    EXPECT_THROW(chooseDisplay("final_gather:rays=4", "--display"), UserError);
    EXPECT_THROW(chooseDisplay("flat:", "--display"), UserError);
}

// One unit square floor cut into 2 x 2 equal quads with B = 1, 2, 3, 4 (in element order).
struct FourQuads {
    Mesh mesh;
    std::vector<Rgb> b;
    FourQuads() {
        Scene scene;
        scene.name = "four";
        scene.surfaces.push_back({"floor", Rgb(0.5), Rgb(0.0)});
        scene.polygons.push_back(test::quad(Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 0), 0));
        auto driver = test::makeDriver(scene, "uniform:max_edge=0.5", "exact", "direct");
        mesh = driver->mesh();
        for (std::size_t i = 0; i < mesh.size(); ++i) b.push_back(Rgb(double(i + 1), 10.0 * double(i + 1), 0.0));
    }
};

TEST(Display, FlatShowsTheElementValue) {
    const FourQuads four;
    ASSERT_EQ(four.mesh.size(), 4u);
    auto flat = prepared("flat", four.mesh, four.b);
    Rng rng(1, 0);
    for (std::size_t i = 0; i < 4; ++i)
        for (const Vec3& p : pointsIn(four.mesh, i, 8, rng)) EXPECT_EQ(flat->radiosityAt(long(i), p, 0), four.b[i]);
}

// Gouraud by hand: the centre vertex is shared by the four equal quads, so its value is their
// mean (1 + 2 + 3 + 4) / 4 = 2.5; a corner of the square has its one quad's value; an edge
// midpoint the mean of its two quads. Inside a square element the mean value coordinates are
// bilinear at the centre (equal weights): the mean of its four vertex values. Along an edge
// the value is linear between the edge's two vertices.
TEST(Display, GouraudInterpolatesTheVertexAverages) {
    const FourQuads four;
    auto gouraud = prepared("gouraud", four.mesh, four.b);
    for (std::size_t i = 0; i < 4; ++i) {
        const Element& e = four.mesh.elements[i];
        std::vector<double> expected_at;
        for (int v : e.vertex_ids) {
            const Vec3& p = four.mesh.points[std::size_t(v)];
            double sum = 0.0;
            int count = 0;
            for (std::size_t j = 0; j < 4; ++j)  // every quad with this vertex (all of area 1/4)
                for (int w : four.mesh.elements[j].vertex_ids)
                    if (glm::length(four.mesh.points[std::size_t(w)] - p) < 1e-12) sum += four.b[j].r, ++count;
            expected_at.push_back(sum / count);
            const Rgb shown = gouraud->radiosityAt(long(i), p, 0);
            EXPECT_NEAR(shown.r, sum / count, 1e-12);
            EXPECT_NEAR(shown.g, 10.0 * sum / count, 1e-11);
        }
        const Vec3 centre = e.centroid;
        const double mean = (expected_at[0] + expected_at[1] + expected_at[2] + expected_at[3]) / 4.0;
        EXPECT_NEAR(gouraud->radiosityAt(long(i), centre, 0).r, mean, 1e-12) << i;
        const Vec3 a = four.mesh.points[std::size_t(e.vertex_ids[0])], c = four.mesh.points[std::size_t(e.vertex_ids[1])];
        EXPECT_NEAR(gouraud->radiosityAt(long(i), 0.75 * a + 0.25 * c, 0).r, 0.75 * expected_at[0] + 0.25 * expected_at[1],
                    1e-12);
    }
    // The centre vertex shows 2.5 from any of its quads (continuity across elements).
    for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(gouraud->radiosityAt(long(i), Vec3(0.5, 0, 0.5), 0).r, 2.5, 1e-12);
}

// Final gathering's two halves on the furnace, in closed form: every point sees only the
// cube, all of which emits E = 1, so the direct light is D = E = 1 and the gathered
// indirect light I = B - E = 1; with rho = 0.5, direct alone gives E + rho D = 1.5, indirect
// alone E + rho I = 1.5, both E + rho (D + I) = 2.
TEST(Display, FinalGatherDirectAndIndirectOnTheFurnace) {
    const Mesh mesh = meshOf("scenes/furnace_cube/furnace_cube.json", "uniform:max_edge=0.25");
    const std::vector<Rgb> b(mesh.size(), Rgb(2.0));
    for (const auto& [spec, exact] : {std::pair{"final_gather:indirect=false,light_samples=64", 1.5},
                                      std::pair{"final_gather:direct=false,samples=64", 1.5},
                                      std::pair{"final_gather:samples=64,light_samples=64", 2.0}}) {
        auto display = prepared(spec, mesh, b);
        double sum = 0.0, sum2 = 0.0;
        std::size_t n = 0;
        for (const auto& [element, p] : furnacePoints(mesh, 8, 9)) {
            const double v = display->radiosityAt(element, p, n).r;
            sum += v, sum2 += v * v, ++n;
        }
        const double mean = sum / double(n);
        const double standard_error = std::sqrt(std::max(0.0, sum2 / double(n) - mean * mean) / double(n));
        std::printf("%s: mean %.5f (exact %.1f), standard error %.2g over %zu points\n", spec, mean, exact,
                    standard_error, n);
        EXPECT_NEAR(mean, exact, 4.0 * standard_error + 1e-12) << spec;
        EXPECT_LT(standard_error, 0.01) << spec;  // the test has the power to see a 4% bias
        if (std::string(spec).find("indirect=false") != std::string::npos) continue;
        const nlohmann::json statistics = display->statistics();
        EXPECT_GE(statistics.value("rays", 0ull), 64ull * n) << spec;  // at least the hemisphere rays
    }
}

// The test (lecture section 7): final gathering from a COARSE solution (uniform
// max_edge 0.2, hemicube) is closer to the path-traced reference at the probe points than
// Gouraud display of a FINER one (max_edge 0.05), in the error measure's probe L1.
TEST(Display, FinalGatherFromCoarseBeatsGouraudFromFine) {
    const Scene scene = loadScene(kSource + "/scenes/cornell_box/cornell_box.json");
    const Reference reference = readReference(defaultReferencePath(scene));
    ASSERT_EQ(reference.scene_hash, hashScene(scene)) << "scenes/cornell_box/reference.json is stale";
    auto coarse = test::makeDriver(scene, "uniform:max_edge=0.2", "hemicube", "southwell:tolerance=1e-5");
    coarse->solve();
    auto fine = test::makeDriver(scene, "uniform:max_edge=0.05", "hemicube", "southwell:tolerance=1e-5");
    fine->solve();
    const std::vector<Rgb>& coarse_b = coarse->latest()->radiosity;
    auto gather = prepared("final_gather:samples=2048,light_samples=512", coarse->mesh(), coarse_b);
    auto gouraud_coarse = prepared("gouraud", coarse->mesh(), coarse_b);
    const ErrorReport gathered = measureError(coarse->mesh(), coarse_b, reference, *gather);
    const ErrorReport gouraud_fine = measureError(fine->mesh(), fine->latest()->radiosity, reference);
    const ErrorReport gouraud_of_coarse = measureError(coarse->mesh(), coarse_b, reference, *gouraud_coarse);
    const ErrorReport plain_coarse = measureError(coarse->mesh(), coarse_b, reference);
    std::printf("probe L1: final gather from %zu elements %.2f%%, Gouraud from %zu elements %.2f%%, Gouraud from %zu "
                "elements %.2f%% (reference noise %.2f%%)\n",
                coarse->mesh().size(), 100 * gathered.probe_smooth_l1, fine->mesh().size(),
                100 * gouraud_fine.probe_smooth_l1, coarse->mesh().size(), 100 * plain_coarse.probe_smooth_l1,
                100 * gathered.noise_probe_l1);
    EXPECT_LT(gathered.probe_smooth_l1, gouraud_fine.probe_smooth_l1);
    // The display overload with `gouraud` is the plain measure, to the bit.
    EXPECT_EQ(gouraud_of_coarse.probe_smooth_l1, plain_coarse.probe_smooth_l1);
    EXPECT_EQ(gouraud_of_coarse.probe_smooth_linf, plain_coarse.probe_smooth_linf);
    // Surface errors and flat probes do not depend on the display.
    EXPECT_EQ(gathered.surface_max, plain_coarse.surface_max);
    EXPECT_EQ(gathered.probe_flat_l1, plain_coarse.probe_flat_l1);
}

// ---- `radiosity render` end to end -------------------------------------------------------

struct Result {
    int status;
    std::string output;
};

Result radiosity(const std::string& arguments) {
    const fs::path log = fs::temp_directory_path() / ("rad_render_" + std::to_string(::getpid()) + ".log");
    const std::string command = std::string(RAD_BINARY_DIR) + "/bin/radiosity " + arguments + " >" + log.string() + " 2>&1";
    const int raw = std::system(command.c_str());
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    fs::remove(log);
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, text.str()};
}

struct Png {
    int width = 0, height = 0;
    std::vector<unsigned char> rgb;
};

Png readPng(const fs::path& file) {
    Png png;
    int channels = 0;
    unsigned char* data = stbi_load(file.c_str(), &png.width, &png.height, &channels, 3);
    if (data) {
        png.rgb.assign(data, data + std::size_t(png.width) * std::size_t(png.height) * 3);
        stbi_image_free(data);
    }
    return png;
}

class RenderCli : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("rad_render_test_" + std::to_string(::getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path solve() {
        const fs::path out = dir_ / "solved";
        const Result r = radiosity("solve " + kSource + "/scenes/cornell_box/cornell_box.json --mesher uniform:max_edge=0.2 "
                                   "--out " + out.string() + " --quiet");
        EXPECT_EQ(r.status, 0) << r.output;
        return out;
    }
    fs::path dir_;
};

TEST_F(RenderCli, WritesAPngOfTheRightSizeThatIsNotBlack) {
    const fs::path solved = solve();
    for (const char* display : {"flat", "gouraud", "final_gather:samples=16,light_samples=4"}) {
        const fs::path png = dir_ / (std::string(display).substr(0, 5) + ".png");
        const Result r = radiosity("render " + solved.string() + " --display " + display + " --size 96x64 --out " + png.string());
        ASSERT_EQ(r.status, 0) << r.output;
        const Png image = readPng(png);
        ASSERT_EQ(image.width, 96) << display;
        ASSERT_EQ(image.height, 64) << display;
        double mean = 0.0;
        for (unsigned char c : image.rgb) mean += c;
        mean /= double(image.rgb.size());
        EXPECT_GT(mean, 40.0) << display;  // the lit room, not black (the background is 0.16 grey = 41)
        // The centre pixel sees the back wall of the lit room: brighter than the background.
        const std::size_t centre = (std::size_t(32) * 96 + 48) * 3;
        EXPECT_GT(int(image.rgb[centre]) + image.rgb[centre + 1] + image.rgb[centre + 2], 3 * 80) << display;
    }
    // The default name, in the folder; and the same seed gives the same file on 1 and 2 threads.
    const Result r1 = radiosity("render " + solved.string() + " --display final_gather:samples=8,light_samples=4 "
                                "--size 64x48 --threads 1 --seed 3 --quiet");
    ASSERT_EQ(r1.status, 0) << r1.output;
    ASSERT_TRUE(fs::exists(solved / "render.png"));
    const Png one = readPng(solved / "render.png");
    const Result r2 = radiosity("render " + solved.string() + " --display final_gather:samples=8,light_samples=4 "
                                "--size 64x48 --threads 2 --seed 3 --out " + (dir_ / "two.png").string() + " --quiet");
    ASSERT_EQ(r2.status, 0) << r2.output;
    EXPECT_EQ(one.rgb, readPng(dir_ / "two.png").rgb);
    const Result r3 = radiosity("render " + solved.string() + " --display final_gather:samples=8,light_samples=4 "
                                "--size 64x48 --seed 4 --out " + (dir_ / "other.png").string() + " --quiet");
    ASSERT_EQ(r3.status, 0) << r3.output;
    EXPECT_NE(one.rgb, readPng(dir_ / "other.png").rgb);  // another seed, other noise
}

// A solve that refined its mesh: render reads the final mesh back from solution.vtp (the first
// mesh the mesher rebuilds is not the solution's). The image is of every element of
// elements.csv, more than the first mesh's, and flat display of the refined mesh is the same
// picture on 1 and 2 threads.
TEST_F(RenderCli, RendersASolveThatRefinedItsMesh) {
    const fs::path first = dir_ / "first", refined = dir_ / "refined";
    const std::string scene = kSource + "/scenes/cornell_box/cornell_box.json";
    Result r = radiosity("solve " + scene + " --mesher adaptive:max_edge=0.2,refinements=0 --solver gauss_seidel --out " +
                         first.string() + " --quiet");
    ASSERT_EQ(r.status, 0) << r.output;
    r = radiosity("solve " + scene + " --mesher adaptive:max_edge=0.2,refinements=1 --solver gauss_seidel --out " +
                  refined.string() + " --quiet");
    ASSERT_EQ(r.status, 0) << r.output;
    auto rows = [](const fs::path& csv) {
        std::ifstream in(csv);
        std::string line;
        std::size_t n = 0;
        while (std::getline(in, line)) n += !line.empty();
        return n - 1;  // less the header
    };
    const std::size_t n_first = rows(first / "elements.csv"), n_refined = rows(refined / "elements.csv");
    ASSERT_GT(n_refined, n_first);
    for (const char* display : {"flat", "gouraud", "final_gather:samples=8,light_samples=4"}) {
        const fs::path png = dir_ / (std::string(display).substr(0, 5) + ".png");
        r = radiosity("render " + refined.string() + " --display " + display + " --size 96x64 --out " + png.string());
        ASSERT_EQ(r.status, 0) << display << "\n" << r.output;
        EXPECT_NE(r.output.find("of " + std::to_string(n_refined) + " elements (the refined mesh"), std::string::npos)
            << r.output;
        const Png image = readPng(png);
        ASSERT_EQ(image.width, 96) << display;
        const std::size_t centre = (std::size_t(32) * 96 + 48) * 3;  // the back wall of the lit room
        EXPECT_GT(int(image.rgb[centre]) + image.rgb[centre + 1] + image.rgb[centre + 2], 3 * 80) << display;
    }
    r = radiosity("render " + refined.string() + " --display flat --size 64x48 --threads 1 --out " + (dir_ / "one.png").string() +
                  " --quiet");
    ASSERT_EQ(r.status, 0) << r.output;
    r = radiosity("render " + refined.string() + " --display flat --size 64x48 --threads 2 --out " + (dir_ / "two.png").string() +
                  " --quiet");
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(readPng(dir_ / "one.png").rgb, readPng(dir_ / "two.png").rgb);
    // The unrefined solve still renders from the rebuilt first mesh.
    r = radiosity("render " + first.string() + " --display flat --size 64x48 --out " + (dir_ / "first.png").string());
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("of " + std::to_string(n_first) + " elements with"), std::string::npos) << r.output;
}

TEST_F(RenderCli, KernelsListsTheDisplays) {
    const Result r = radiosity("kernels");
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* word : {"displays", "flat", "gouraud [reference]", "final_gather", "light_samples", "indirect"})
        EXPECT_NE(r.output.find(word), std::string::npos) << word << "\n" << r.output;
}

// Bad input: one line on stderr naming what is wrong, exit 2, no image.
TEST_F(RenderCli, BadInputExitsTwoWithOneLine) {
    auto expectRefused = [&](const std::string& arguments, const std::string& names) {
        const Result r = radiosity(arguments);
        EXPECT_EQ(r.status, 2) << arguments << "\n" << r.output;
        EXPECT_NE(r.output.find(names), std::string::npos) << arguments << "\n" << r.output;
        EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << arguments << "\n" << r.output;
    };
    expectRefused("render " + (dir_ / "missing").string(), "no such folder");
    expectRefused("render " + dir_.string(), "not a `radiosity solve` output folder");
    const fs::path solved = solve();
    expectRefused("render " + solved.string() + " --display phong", "unknown display kernel 'phong'");
    expectRefused("render " + solved.string() + " --display final_gather:samples=-1", "samples");
    expectRefused("render " + solved.string() + " --size 640", "--size");
    expectRefused("render " + solved.string() + " --camera 1,2,3", "--camera");
    expectRefused("render " + solved.string() + " --out " + (dir_ / "nowhere" / "x.png").string(), "no such folder");
    {  // one element too many: the last line again
        std::ifstream in(solved / "elements.csv");
        std::string line, last;
        while (std::getline(in, line))
            if (!line.empty()) last = line;
        in.close();
        std::ofstream(solved / "elements.csv", std::ios::app) << last << '\n';
    }
    expectRefused("render " + solved.string(), "elements.csv");
    {  // a solve that refined its mesh, without the solution.vtp that holds its final mesh
        std::ifstream in(solved / "run.json");
        nlohmann::json run;
        in >> run;
        run["refinements"] = nlohmann::json::array({nlohmann::json::object()});
        std::ofstream(solved / "run.json") << run.dump();
    }
    fs::remove(solved / "solution.vtp");
    expectRefused("render " + solved.string(), "solution.vtp");
    std::ofstream(solved / "run.json") << "{\"scene\": 3}";
    expectRefused("render " + solved.string(), "run.json");
    EXPECT_FALSE(fs::exists(solved / "render.png"));
}

}  // namespace
