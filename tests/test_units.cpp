// Reports in the scene's units (issue 14, point 2): `radiosity info` gives areas in m^2 and
// powers in W whatever unit the scene declares, names that unit, and the edge the uniform
// mesher's max_edge = 0 resolves to; the memory guard's advice for max_edge = 0 is a smaller
// `elements` target (or, when the input polygons alone do not fit, a solver without F).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "core/driver.h"
#include "meshers/uniform.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;

namespace rad {
namespace {

const std::string kRadiosity = std::string(RAD_BINARY_DIR) + "/bin/radiosity";
const fs::path kScenes = fs::path(RAD_SOURCE_DIR) / "scenes";
const std::string kMetres = (kScenes / "cornell_box" / "cornell_box.json").string();
const std::string kMillimetres = (kScenes / "cornell_box_mm" / "cornell_box_mm.json").string();

struct Result {
    int status = -1;
    std::string out, err;
};

Result run(const std::string& arguments) {
    const fs::path dir = fs::temp_directory_path() / ("rad_units_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const int raw = std::system((kRadiosity + " " + arguments + " >" + (dir / "out").string() + " 2>" +
                                 (dir / "err").string()).c_str());
    Result r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    std::stringstream out, err;
    out << std::ifstream(dir / "out").rdbuf();
    err << std::ifstream(dir / "err").rdbuf();
    r.out = out.str(), r.err = err.str();
    fs::remove_all(dir);
    return r;
}

// info's surface table: name -> area (the third column).
std::map<std::string, double> surfaceAreas(const std::string& info) {
    std::map<std::string, double> areas;
    std::istringstream lines(info);
    const std::regex row(R"(^(\S+)\s+(\d+)\s+(\S+)\s+\S+ \S+ \S+\s+\S+ \S+ \S+\s*$)");
    for (std::string line; std::getline(lines, line);) {
        std::smatch m;
        if (std::regex_match(line, m, row)) areas[m[1]] = std::stod(m[3]);
    }
    return areas;
}

double numberAfter(const std::string& text, const std::string& label) {
    const std::size_t at = text.find(label);
    if (at == std::string::npos) return NAN;
    return std::stod(text.substr(at + label.size()));
}

TEST(Units, InfoOfTheMillimetreBoxGivesTheMetreBoxsAreasAndPowers) {
    const Result m = run("info " + kMetres + " --mesher uniform");
    const Result mm = run("info " + kMillimetres);
    ASSERT_EQ(m.status, 0) << m.err;
    ASSERT_EQ(mm.status, 0) << mm.err;
    EXPECT_NE(m.out.find("units: none declared, coordinates taken as metres"), std::string::npos) << m.out;
    EXPECT_NE(mm.out.find("units: mm (1 mm = 0.001 m)"), std::string::npos) << mm.out;

    const auto areas_m = surfaceAreas(m.out), areas_mm = surfaceAreas(mm.out);
    ASSERT_EQ(areas_m.size(), 8u) << m.out;
    ASSERT_EQ(areas_mm.size(), 8u) << mm.out;
    for (const auto& [name, area] : areas_m) {
        ASSERT_TRUE(areas_mm.count(name)) << name;
        EXPECT_NEAR(areas_mm.at(name), area, 1e-5 * area) << name;  // six digits printed
    }
    EXPECT_NEAR(areas_m.at("floor"), 0.308231, 1e-6);  // 556 mm x 559 mm, as measured
    EXPECT_NEAR(areas_m.at("light"), 0.01365, 1e-6);   // 130 mm x 105 mm
    // Totals: 1.9207 m^2, and the light's B_e A = pi (17 + 12 + 4) W/m^2 x 0.01365 m^2 = 1.41513 W.
    EXPECT_NEAR(numberAfter(mm.out, "total area "), 1.9207, 1e-4) << mm.out;
    EXPECT_NEAR(numberAfter(m.out, "total area "), 1.9207, 1e-4) << m.out;
    EXPECT_NEAR(numberAfter(mm.out, "emitted power "), std::acos(-1.0) * 33.0 * 0.01365, 1e-5) << mm.out;
    EXPECT_NEAR(numberAfter(m.out, "emitted power "), numberAfter(mm.out, "emitted power "), 1e-5);
    EXPECT_NE(mm.out.find("m^2, emitted power"), std::string::npos) << mm.out;

    // The edge max_edge = 0 resolves to: in millimetres 1000 times the metre box's, the same elements.
    const double edge_m = numberAfter(m.out, "(max_edge from elements=2000: ");
    const double edge_mm = numberAfter(mm.out, "(max_edge from elements=2000: ");
    EXPECT_NEAR(edge_mm, 1000.0 * edge_m, 1e-3 * edge_mm) << m.out << mm.out;
    EXPECT_NE(mm.out.find(" mm): "), std::string::npos) << mm.out;
    EXPECT_EQ(m.out.find("mm): "), std::string::npos) << m.out;
    EXPECT_NE(m.out.find("scene units): "), std::string::npos) << m.out;
}

TEST(Units, TheReportedEdgeIsTheOneTheMeshIsBuiltWith) {
    const Scene scene = loadScene(kMillimetres);
    const auto choice = chooseKernel<Mesher>("uniform", "test");
    const double h = uniformMeshEdge(scene, choice.params);
    Driver driver(std::make_shared<Scene>(scene), {}, {});
    driver.setMesher(choice);
    const Mesh& mesh = driver.mesh();
    EXPECT_EQ(double(mesh.size()), uniformElementCount(scene, h));
    EXPECT_LE(mesh.size(), 2000u);
    // The smallest such edge: a little smaller gives more than the target.
    EXPECT_GT(uniformElementCount(scene, 0.999 * h), 2000.0);
    // Every element edge is at most h (up to rounding).
    double longest = 0.0;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const auto p = mesh.polygon(i);
        for (std::size_t k = 0; k < p.size(); ++k) longest = std::max(longest, glm::length(p[(k + 1) % p.size()] - p[k]));
    }
    EXPECT_LE(longest, h * (1 + 1e-9));
    EXPECT_GT(longest, 0.5 * h);
    // A max_edge given is the edge.
    EXPECT_EQ(uniformMeshEdge(scene, chooseKernel<Mesher>("uniform:max_edge=25", "test").params), 25.0);
}

TEST(Units, TheMemoryGuardSuggestsASmallerElementsTargetForMaxEdgeZero) {
    // 1 MB: the 1,988 elements' dense F (31.6 MB) does not fit; 318 elements' (0.81 MB) does.
    const fs::path out = fs::temp_directory_path() / ("rad_units_out_" + std::to_string(::getpid()));
    fs::remove_all(out);
    const Result refused = run("solve " + kMillimetres + " --solver jacobi --memory-budget 0.001 --quiet --out " + out.string());
    EXPECT_EQ(refused.status, 2) << refused.err;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_EQ(refused.err.find("max_edge=0 or more"), std::string::npos) << refused.err;  // the old advice
    const std::smatch m = [&] {
        std::smatch found;
        std::regex_search(refused.err, found, std::regex(R"(use uniform:elements=(\d+) or fewer)"));
        return found;
    }();
    ASSERT_FALSE(m.empty()) << refused.err;
    const long fits = std::stol(m[1]);
    EXPECT_EQ(fits, long(0.9 * std::sqrt(1e6 / 8.0)));  // 0.9 of the elements whose F of doubles fits
    // The advice, taken, fits.
    const Result taken = run("solve " + kMillimetres + " --mesher uniform:elements=" + std::to_string(fits) +
                             " --solver jacobi --memory-budget 0.001 --quiet --reference none --out " + out.string());
    EXPECT_EQ(taken.status, 0) << taken.err;
    fs::remove_all(out);
}

TEST(Units, TheMemoryGuardSaysWhenTheInputPolygonsAloneDoNotFit) {
    // Lucy's box: 33,000 input polygons, each at least one element; a dense F of them is 9 GB.
    const Result r = run("solve " + (kScenes / "lucy_box" / "lucy_box.json").string() +
                         " --mesher uniform --solver jacobi --memory-budget 1 --quiet --out " +
                         (fs::temp_directory_path() / "rad_units_lucy_never").string());
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("input polygons alone make more elements than fit"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("use a solver that stores no form factors ("), std::string::npos) << r.err;
    for (const char* solver : {"hierarchical", "stochastic_jacobi"}) EXPECT_NE(r.err.find(solver), std::string::npos) << solver;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

}  // namespace
}  // namespace rad
