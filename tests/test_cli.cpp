// The `radiosity` command end to end: a solve writes every output file with the right
// contents, and bad input exits 2 with one line naming the file, leaving no output folder.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

const std::string kRadiosity = std::string(RAD_BINARY_DIR) + "/bin/radiosity";

struct Result {
    int status;
    std::string output;  // stdout and stderr
};

Result run(const std::string& arguments) {
    const fs::path log = fs::temp_directory_path() / ("rad_cli_" + std::to_string(::getpid()) + ".log");
    const std::string command = kRadiosity + " " + arguments + " >" + log.string() + " 2>&1";
    const int raw = std::system(command.c_str());
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    fs::remove(log);
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, text.str()};
}

std::string slurp(const fs::path& file) {
    std::ifstream in(file);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

class Cli : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("rad_cli_test_" + std::to_string(::getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path write(const std::string& name, const std::string& text) {
        std::ofstream(dir_ / name) << text;
        return dir_ / name;
    }
    fs::path dir_;
};

// A cube room written as JSON: rho 0.5, the floor emits 1 (REFERENCE.md values).
const char* kCubeRoom = R"({
  "description": "unit cube room",
  "surfaces": [
    {"name": "floor", "reflectance": 0.5, "emitted_radiosity": 1,
     "polygons": [[[0,0,0],[0,0,1],[1,0,1],[1,0,0]]]},
    {"name": "ceiling", "reflectance": 0.5, "polygons": [[[0,1,0],[1,1,0],[1,1,1],[0,1,1]]]},
    {"name": "walls", "reflectance": 0.5, "polygons": [
      [[0,0,0],[0,1,0],[0,1,1],[0,0,1]], [[1,0,0],[1,0,1],[1,1,1],[1,1,0]],
      [[0,0,0],[1,0,0],[1,1,0],[0,1,0]], [[0,0,1],[0,1,1],[1,1,1],[1,0,1]]]}
  ]
})";

TEST_F(Cli, SolveWritesEveryFile) {
    const fs::path scene = write("room.json", kCubeRoom);
    const fs::path out = dir_ / "out";
    const Result r = run("solve " + scene.string() + " --mesher none --form-factors exact --solver "
                         "southwell:tolerance=1e-10 --out " + out.string() + " --quiet --snapshots --write-form-factors");
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* file : {"elements.csv", "convergence.csv", "form_factors.mtx", "solution.vtp", "snapshots.pvd",
                             "run.json", "snapshots/iteration_000000.vtp"})
        EXPECT_TRUE(fs::exists(out / file)) << file;

    // elements.csv: header, then the reference radiosities.
    std::ifstream elements(out / "elements.csv");
    std::string header;
    std::getline(elements, header);
    EXPECT_EQ(header,
              "id,surface,area,cx,cy,cz,nx,ny,nz,rho_r,rho_g,rho_b,emission_r,emission_g,emission_b,radiosity_r,"
              "radiosity_g,radiosity_b,parent");
    std::vector<std::vector<std::string>> rows;
    for (std::string line; std::getline(elements, line);) {
        std::vector<std::string> fields;
        std::stringstream in(line);
        for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
        rows.push_back(fields);
    }
    ASSERT_EQ(rows.size(), 6u);
    EXPECT_EQ(rows[0][1], "floor");
    EXPECT_NEAR(std::stod(rows[0][15]), 1.0909090981, 1e-8);
    EXPECT_NEAR(std::stod(rows[1][16]), 0.1817458261, 1e-8);
    EXPECT_NEAR(std::stod(rows[2][17]), 0.1818362689, 1e-8);
    EXPECT_DOUBLE_EQ(std::stod(rows[0][12]), 1.0);

    // form_factors.mtx: 6 x 6, 30 non-zeros (no self terms), F_floor,ceiling = 0.19982...
    std::ifstream mtx(out / "form_factors.mtx");
    std::string line;
    std::getline(mtx, line);
    EXPECT_EQ(line, "%%MatrixMarket matrix coordinate real general");
    while (std::getline(mtx, line) && line[0] == '%') {
    }
    EXPECT_EQ(line, "6 6 30");
    bool found = false;
    for (int i, j; mtx >> i >> j;) {
        double f;
        mtx >> f;
        if (i == 1 && j == 2) { EXPECT_NEAR(f, 0.1998248957, 1e-9); found = true; }
    }
    EXPECT_TRUE(found);

    // run.json
    const auto run_json = nlohmann::json::parse(slurp(out / "run.json"));
    EXPECT_EQ(run_json["schema_version"], 1);
    EXPECT_EQ(run_json["kernels"]["solver"]["name"], "southwell");
    EXPECT_DOUBLE_EQ(run_json["kernels"]["solver"]["parameters"]["tolerance"].get<double>(), 1e-10);
    EXPECT_EQ(run_json["elements"], 6);
    EXPECT_TRUE(run_json["converged"].get<bool>());
    EXPECT_LE(run_json["residual"].get<double>(), 1e-10);
    EXPECT_GT(run_json["peak_memory_bytes"].get<double>(), 0);
    for (const char* stage : {"mesh", "form_factors", "solve"}) EXPECT_TRUE(run_json["times_s"].contains(stage));

    // convergence.csv: iteration 0 first, residual 1 (nothing shot yet... B = E, dB = E).
    std::ifstream convergence(out / "convergence.csv");
    std::getline(convergence, line);
    EXPECT_EQ(line, "iteration,time_s,residual,unshot_power");
    std::getline(convergence, line);
    EXPECT_EQ(line.substr(0, 2), "0,");

    // solution.vtp and the series.
    const std::string vtp = slurp(out / "solution.vtp");
    EXPECT_NE(vtp.find("NumberOfPolys=\"6\""), std::string::npos);
    EXPECT_NE(vtp.find("Name=\"radiosity_smooth\""), std::string::npos);
    for (const char* array : {"radiosity", "emission", "reflectance", "area", "surface", "unshot"})
        EXPECT_NE(vtp.find(std::string("Name=\"") + array + "\""), std::string::npos) << array;
    const std::string pvd = slurp(out / "snapshots.pvd");
    EXPECT_NE(pvd.find("snapshots/iteration_000000.vtp"), std::string::npos);
    EXPECT_NE(pvd.find("snapshots/iteration_000001.vtp"), std::string::npos);
    for (const auto& entry : fs::directory_iterator(dir_)) EXPECT_EQ(entry.path().filename().string().find(".out.partial"), std::string::npos);
}

TEST_F(Cli, GatheringSolverWritesResidualAndStopsAtMaxIterationsWithExit0) {
    const fs::path scene = write("room.json", kCubeRoom);
    const Result r = run("solve " + scene.string() + " --mesher uniform:max_edge=0.5 --solver "
                         "jacobi:tolerance=1e-12,max_iterations=4 --out " + (dir_ / "out").string() +
                         " --snapshot-every 1");
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("did not converge after 4 iterations"), std::string::npos) << r.output;
    const auto run_json = nlohmann::json::parse(slurp(dir_ / "out" / "run.json"));
    EXPECT_FALSE(run_json["converged"].get<bool>());
    EXPECT_EQ(run_json["iterations"], 4);
    for (int k = 0; k <= 4; ++k) {
        char name[64];
        std::snprintf(name, sizeof name, "snapshots/iteration_%06d.vtp", k);
        EXPECT_TRUE(fs::exists(dir_ / "out" / name)) << name;
    }
    EXPECT_NE(slurp(dir_ / "out" / "solution.vtp").find("Name=\"residual\""), std::string::npos);
}

TEST_F(Cli, ExistingOutputNeedsForce) {
    const fs::path scene = write("room.json", kCubeRoom);
    fs::create_directories(dir_ / "out");
    Result r = run("solve " + scene.string() + " --mesher none --out " + (dir_ / "out").string());
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find("--force"), std::string::npos);
    r = run("solve " + scene.string() + " --mesher none --out " + (dir_ / "out").string() + " --force --quiet");
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_TRUE(fs::exists(dir_ / "out" / "run.json"));
}

TEST_F(Cli, BadInputExits2WithOneLineAndNoOutput) {
    const fs::path good = write("room.json", kCubeRoom);
    struct Case { std::string args, expect; };
    const fs::path bad_json = write("bad.json", "{\n  \"surfaces\": [\n    {\"name\": \"a\",, }\n  ]\n}\n");
    const fs::path bad_mtl = write("bad.mtl", "newmtl m\nKd 1.5 0 0\n");
    const fs::path bad_obj = write("bad.obj", "mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n");
    const std::vector<Case> cases = {
        {"solve " + (dir_ / "missing.obj").string(), "missing.obj"},
        {"solve " + bad_json.string(), "bad.json:3"},
        {"solve " + bad_obj.string(), "bad.mtl:2"},
        {"solve " + good.string() + " --solver jacoby", "valid kernels"},
        {"solve " + good.string() + " --solver jacobi:tol=1", "valid keys"},
        {"solve " + good.string() + " --mesher uniform:max_edge=-1", "out of range"},
        {"solve " + good.string() + " --mesher uniform:max_edge=0.01 --memory-budget 0.001", "memory budget"},
        {"solve " + good.string() + " --out /proc/forbidden/out", "/proc/forbidden"},
        {"solve " + good.string() + " --force --out " + good.string(), "is not a folder"},
        {"solve", "scene"},
        {"frobnicate", ""},
    };
    for (const Case& c : cases) {
        const bool has_out = c.args.find("--out") != std::string::npos;
        const Result r = run(c.args + (has_out ? "" : " --out " + (dir_ / "never").string()));
        EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
        EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.args << "\n" << r.output;
        EXPECT_FALSE(fs::exists(dir_ / "never")) << c.args;
        for (const auto& entry : fs::directory_iterator(dir_))
            EXPECT_EQ(entry.path().filename().string().find("partial"), std::string::npos) << c.args;
    }
}

// Reads radiosity_r of every row of elements.csv, with each row's area.
std::vector<std::pair<double, double>> areaAndRed(const fs::path& csv) {
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    std::vector<std::pair<double, double>> out;
    while (std::getline(in, line)) {
        std::vector<std::string> fields;
        std::stringstream fields_in(line);
        for (std::string f; std::getline(fields_in, f, ',');) fields.push_back(f);
        out.emplace_back(std::stod(fields[2]), std::stod(fields[15]));
    }
    return out;
}

TEST_F(Cli, AnalyticScenesNotInTheRepositoryMatchTheirExactValues) {
    // A furnace room of another shape and reflectance: B = E / (1 - rho) everywhere.
    const double rho = 0.73, e = 2.5, X = 1.3, Y = 0.7, Z = 2.1;
    auto quad = [](double ox, double oy, double oz, double ux, double uy, double uz, double vx, double vy, double vz) {
        char text[400];
        std::snprintf(text, sizeof text, "[[%g,%g,%g],[%g,%g,%g],[%g,%g,%g],[%g,%g,%g]]", ox, oy, oz, ox + ux, oy + uy,
                      oz + uz, ox + ux + vx, oy + uy + vy, oz + uz + vz, ox + vx, oy + vy, oz + vz);
        return std::string(text);
    };
    const std::string faces = quad(0, 0, 0, 0, 0, Z, X, 0, 0) + "," + quad(0, Y, 0, X, 0, 0, 0, 0, Z) + "," +
                              quad(0, 0, 0, 0, Y, 0, 0, 0, Z) + "," + quad(X, 0, 0, 0, 0, Z, 0, Y, 0) + "," +
                              quad(0, 0, 0, X, 0, 0, 0, Y, 0) + "," + quad(0, 0, Z, 0, Y, 0, X, 0, 0);
    const fs::path furnace = write("furnace.json", "{\"surfaces\": [{\"name\": \"room\", \"reflectance\": 0.73, "
                                                   "\"emitted_radiosity\": 2.5, \"polygons\": [" + faces + "]}]}");
    for (const char* solver : {"direct", "jacobi:tolerance=1e-10", "gauss_seidel:tolerance=1e-10", "southwell:tolerance=1e-10"}) {
        const fs::path out = dir_ / ("furnace_" + std::string(solver).substr(0, 5));
        const Result r = run("solve " + furnace.string() + " --mesher uniform:max_edge=0.4 --form-factors exact --solver " +
                             solver + " --out " + out.string() + " --quiet");
        ASSERT_EQ(r.status, 0) << r.output;
        double power = 0, area = 0;
        for (const auto& [a, b] : areaAndRed(out / "elements.csv")) {
            EXPECT_NEAR(b, e / (1 - rho), 1e-6 * e / (1 - rho)) << solver;
            power += a * b;
            area += a;
        }
        // Closed room, uniform rho: sum A B = sum A E / (1 - rho).
        EXPECT_NEAR(power, area * e / (1 - rho), 1e-7 * area * e / (1 - rho)) << solver;
    }

    // Two opposed 2 x 1 rectangles at distance 1 (F = 0.2858753849), one patch each:
    // B1 = E / (1 - rho^2 F^2), B2 = rho F B1.
    const fs::path pair = write("pair.json", R"({"surfaces": [
      {"name": "bottom", "reflectance": 0.6, "emitted_radiosity": 1, "polygons": [[[0,0,0],[0,0,1],[2,0,1],[2,0,0]]]},
      {"name": "top", "reflectance": 0.6, "polygons": [[[0,1,0],[2,1,0],[2,1,1],[0,1,1]]]}]})");
    const Result r = run("solve " + pair.string() + " --mesher none --form-factors auto --solver direct --out " +
                         (dir_ / "pair").string() + " --quiet");
    ASSERT_EQ(r.status, 0) << r.output;
    const double f = 0.2858753849, b1 = 1.0 / (1.0 - 0.36 * f * f), b2 = 0.6 * f * b1;
    const auto rows = areaAndRed(dir_ / "pair" / "elements.csv");
    EXPECT_NEAR(rows[0].second, b1, 1e-9);
    EXPECT_NEAR(rows[1].second, b2, 1e-9);
}

TEST_F(Cli, RunJsonStatesTheEffectsAndAutoEqualsAll) {
    // Scenes written here: a grey convex room, the same with one coloured wall, the same
    // with rho = 0, and a dark one.
    std::string room = kCubeRoom;
    const fs::path grey = write("grey.json", room);
    std::string coloured = room;
    const std::string walls = "\"name\": \"walls\", \"reflectance\": 0.5";
    coloured.replace(coloured.find(walls), walls.size(), "\"name\": \"walls\", \"reflectance\": [0.7, 0.2, 0.1]");
    const fs::path colour = write("colour.json", coloured);
    std::string black = room;
    for (std::size_t at; (at = black.find("\"reflectance\": 0.5")) != std::string::npos;)
        black.replace(at, std::string("\"reflectance\": 0.5").size(), "\"reflectance\": 0.0");
    const fs::path noreflect = write("black.json", black);
    std::string dark = room;
    const std::string lit = "\"emitted_radiosity\": 1";
    dark.replace(dark.find(lit), lit.size(), "\"emitted_radiosity\": 0");
    const fs::path unlit = write("dark.json", dark);

    struct Case { fs::path scene; bool visibility, color, interreflection, emitters; };
    for (const Case& c : {Case{grey, false, false, true, true}, Case{colour, false, true, true, true},
                          Case{noreflect, false, false, false, true}, Case{unlit, false, false, true, false}}) {
        std::vector<std::string> csv;
        for (const char* effects : {"auto", "all"}) {
            const fs::path out = dir_ / (c.scene.stem().string() + "_" + effects);
            const Result r = run("solve " + c.scene.string() + " --mesher uniform:max_edge=0.5 --solver direct --effects " +
                                 effects + " --out " + out.string() + " --quiet");
            ASSERT_EQ(r.status, 0) << r.output;
            const auto json = nlohmann::json::parse(slurp(out / "run.json"));
            const bool forced = std::string(effects) == "all";
            EXPECT_EQ(json["effects"]["visibility"]["simulated"].get<bool>(), c.visibility || forced) << c.scene;
            EXPECT_EQ(json["effects"]["color"]["simulated"].get<bool>(), c.color || forced) << c.scene;
            EXPECT_EQ(json["effects"]["interreflection"]["simulated"].get<bool>(), c.interreflection || forced) << c.scene;
            EXPECT_EQ(json["effects"]["emitters"]["simulated"].get<bool>(), c.emitters || forced) << c.scene;
            for (const char* key : {"visibility", "color", "interreflection", "emitters"})
                EXPECT_FALSE(json["effects"][key]["reason"].get<std::string>().empty());
            csv.push_back(slurp(out / "elements.csv"));
        }
        // Auto picks exact in these convex rooms, and --effects all the hemicube: compare
        // per element within the hemicube's error, and exactly where B = E.
        const auto a = areaAndRed(dir_ / (c.scene.stem().string() + "_auto") / "elements.csv");
        const auto b = areaAndRed(dir_ / (c.scene.stem().string() + "_all") / "elements.csv");
        ASSERT_EQ(a.size(), b.size());
        for (std::size_t i = 0; i < a.size(); ++i) {
            if (!c.interreflection || !c.emitters) EXPECT_EQ(a[i].second, b[i].second) << c.scene << " " << i;
            else EXPECT_NEAR(a[i].second, b[i].second, 0.25 * std::abs(b[i].second) + 1e-9) << c.scene << " " << i;
        }
    }
}

TEST_F(Cli, KernelsListsEveryKernelWithParameters) {
    const Result r = run("kernels");
    ASSERT_EQ(r.status, 0);
    for (const char* word : {"none", "uniform", "max_edge", "exact", "direct", "jacobi", "gauss_seidel", "southwell",
                             "tolerance", "max_iterations", "step"})
        EXPECT_NE(r.output.find(word), std::string::npos) << word;
}

TEST_F(Cli, InfoDescribesTheCornellBox) {
    const Result r = run("info " + std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json");
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* word : {"floor", "light", "tall_block", "short_block", "red_wall", "emitters: 1", "elements with uniform"})
        EXPECT_NE(r.output.find(word), std::string::npos) << word << "\n" << r.output;
}

}  // namespace
