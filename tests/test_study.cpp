// `radiosity reference`, the error in `radiosity solve` and `radiosity study`, end to end
// through the command: a reference is written with its provenance, a solve measures its error
// against it (and writes no heavy outputs unless asked), a study of a small grid writes every
// column and non-blank figures, resumes, and reports a run that fails in its row.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

#include "io/output.h"

namespace fs = std::filesystem;

namespace {

const std::string kRadiosity = std::string(RAD_BINARY_DIR) + "/bin/radiosity";

struct Result {
    int status;
    std::string output;
};

Result run(const std::string& arguments) {
    const fs::path log = fs::temp_directory_path() / ("rad_study_" + std::to_string(::getpid()) + ".log");
    const int raw = std::system((kRadiosity + " " + arguments + " >" + log.string() + " 2>&1").c_str());
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    fs::remove(log);
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, text.str()};
}

// The empty Cornell box copied into a fresh folder, with a small reference beside it.
class Study : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = fs::temp_directory_path() / ("rad_study_test_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        for (const char* file : {"cornell_box_empty.json", "cornell_box_empty.obj", "cornell_box_empty.mtl"})
            fs::copy_file(fs::path(RAD_SOURCE_DIR) / "scenes/cornell_box_empty" / file, dir_ / file);
        scene_ = (dir_ / "cornell_box_empty.json").string();
        reference_result_ = run("reference " + scene_ + " --probes 8 --paths-per-probe 128 --min-paths 4096 "
                                "--max-paths 8192 --quiet");
    }
    static void TearDownTestSuite() { fs::remove_all(dir_); }
    static fs::path dir_;
    static std::string scene_;
    static Result reference_result_;
};
fs::path Study::dir_;
std::string Study::scene_;
Result Study::reference_result_;

// Pixel statistics of a PNG: its size, and the fraction of pixels that are not near-white.
struct Picture {
    int width = 0, height = 0;
    double ink = 0;
    std::size_t colours = 0;  // distinct colours (quantised), a blank or one-colour image has few
};
Picture look(const fs::path& png) {
    Picture picture;
    int channels = 0;
    unsigned char* data = stbi_load(png.c_str(), &picture.width, &picture.height, &channels, 3);
    if (!data) return picture;
    std::size_t ink = 0;
    std::set<int> colours;
    const std::size_t n = std::size_t(picture.width) * std::size_t(picture.height);
    for (std::size_t k = 0; k < n; ++k) {
        const unsigned char* p = data + 3 * k;
        if (p[0] < 200 || p[1] < 200 || p[2] < 200) ++ink;
        colours.insert((p[0] / 32) * 64 + (p[1] / 32) * 8 + p[2] / 32);
    }
    stbi_image_free(data);
    picture.ink = double(ink) / double(n);
    picture.colours = colours.size();
    return picture;
}

// Runs the radiosity command with ARGS (its stderr to /dev/null), sends SIGINT after `after`,
// and waits at most a minute for it: its exit status (-1: killed, it ignored the signal) and the
// seconds from the signal to its exit.
struct Interrupted {
    int status = -1;
    double seconds = 0.0;
};
Interrupted interruptAfter(const std::vector<std::string>& args, std::chrono::milliseconds after) {
    std::vector<char*> argv{const_cast<char*>(kRadiosity.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const pid_t child = fork();
    if (child < 0) return {};
    if (child == 0) {
        std::freopen("/dev/null", "w", stderr);
        execv(kRadiosity.c_str(), argv.data());
        _exit(127);
    }
    std::this_thread::sleep_for(after);
    kill(child, SIGINT);
    const auto sent = std::chrono::steady_clock::now();
    int status = 0;
    while (waitpid(child, &status, WNOHANG) == 0) {
        if (std::chrono::steady_clock::now() - sent > std::chrono::seconds(60)) {
            kill(child, SIGKILL);
            waitpid(child, &status, 0);
            return {};
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, seconds};
}

}  // namespace

TEST_F(Study, ReferenceIsWrittenWithItsProvenance) {
    ASSERT_EQ(reference_result_.status, 0) << reference_result_.output;
    std::ifstream in(dir_ / "cornell_box_empty.reference.json");
    const nlohmann::json reference = nlohmann::json::parse(in);
    EXPECT_EQ(reference["surfaces"].size(), 6u);
    EXPECT_EQ(reference["probes"].size(), 6u * 8u);
    for (const char* key : {"seed", "threads", "time_s"}) EXPECT_TRUE(reference["provenance"].contains(key)) << key;
    EXPECT_EQ(reference["scene_hash"].get<std::string>().size(), 16u);
    // A second run does not overwrite it without --force.
    EXPECT_EQ(run("reference " + scene_ + " --quiet").status, 2);
}

TEST_F(Study, SolveMeasuresItsErrorAndWritesNoHeavyOutputsUnlessAsked) {
    ASSERT_EQ(reference_result_.status, 0) << reference_result_.output;
    const fs::path out = dir_ / "solve";
    const Result r = run("solve " + scene_ + " --mesher uniform:max_edge=0.1 --form-factors hemicube:resolution=64 "
                         "--solver southwell:tolerance=1e-4 --out " + out.string() + " --force");
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("error: worst face "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(", worst surface "), std::string::npos) << r.output;
    std::ifstream in(out / "run.json");
    const nlohmann::json runjson = nlohmann::json::parse(in);
    ASSERT_TRUE(runjson.contains("error"));
    const auto& error = runjson["error"];
    EXPECT_GT(error["surface_max"].get<double>(), 0.0);
    EXPECT_LT(error["surface_max"].get<double>(), 0.5);  // a converged hemicube solution is not far off
    EXPECT_GE(error["surface_max"].get<double>(), error["surface_mean"].get<double>());
    EXPECT_EQ(error["surfaces"].size(), 6u);
    EXPECT_EQ(error["probes"].get<int>() + error["probes_left_out"].get<int>(), 48);
    for (const char* key : {"mesh", "form_factors", "solve", "output", "total_wall", "total_cpu"})
        EXPECT_TRUE(runjson["times_s"].contains(key)) << key;
    EXPECT_FALSE(fs::exists(out / "form_factors.mtx"));
    EXPECT_FALSE(fs::exists(out / "snapshots.pvd"));
    // --reference none: no error block.
    ASSERT_EQ(run("solve " + scene_ + " --mesher uniform:max_edge=0.2 --reference none --quiet --force --out " +
                  out.string()).status, 0);
    std::ifstream again(out / "run.json");
    EXPECT_FALSE(nlohmann::json::parse(again).contains("error"));
}

// --display reads the error's probes through a display kernel (final gathering: one more bounce
// per probe, issue 10's "timing final gathering against the path tracer"), times it as the run's
// display time, and leaves the surface means (not read through any display) as they were.
TEST_F(Study, SolveReadsTheProbesThroughADisplayKernelAndTimesIt) {
    ASSERT_EQ(reference_result_.status, 0) << reference_result_.output;
    const std::string common = "solve " + scene_ + " --mesher uniform:max_edge=0.2 --form-factors hemicube:resolution=64 "
                               "--solver southwell:tolerance=1e-4 --force --quiet --out ";
    ASSERT_EQ(run(common + (dir_ / "gouraud").string()).status, 0);
    const Result r = run(common + (dir_ / "gathered").string() + " --display final_gather:samples=1024,light_samples=256");
    ASSERT_EQ(r.status, 0) << r.output;
    auto read = [](const fs::path& folder) {
        std::ifstream in(folder / "run.json");
        return nlohmann::json::parse(in);
    };
    const nlohmann::json gouraud = read(dir_ / "gouraud"), gathered = read(dir_ / "gathered");
    ASSERT_TRUE(gathered.contains("error"));
    EXPECT_EQ(gathered["kernels"]["display"]["name"], "final_gather");
    EXPECT_EQ(gathered["kernels"]["display"]["parameters"]["samples"], 1024);
    // 48 probes x (1024 hemisphere + 256 shadow rays), but for probes on the light (no direct light to sample there).
    EXPECT_GT(gathered["kernels"]["display"]["statistics"]["rays"].get<double>(), 40.0 * 1024);
    EXPECT_GT(gathered["times_s"]["display"].get<double>(), 0.0);
    EXPECT_EQ(gouraud["times_s"]["display"].get<double>(), 0.0);
    EXPECT_FALSE(gouraud["kernels"].contains("display"));
    EXPECT_DOUBLE_EQ(gathered["error"]["surface_max"].get<double>(), gouraud["error"]["surface_max"].get<double>());
    EXPECT_DOUBLE_EQ(gathered["error"]["probe_flat_l1"].get<double>(), gouraud["error"]["probe_flat_l1"].get<double>());
    const double smooth_gouraud = gouraud["error"]["probe_smooth_l1"].get<double>();
    const double smooth_gathered = gathered["error"]["probe_smooth_l1"].get<double>();
    EXPECT_NE(smooth_gathered, smooth_gouraud);
    std::printf("probe error at 90 elements: Gouraud %.2f%%, final gathering %.2f%%\n", 100 * smooth_gouraud,
                100 * smooth_gathered);
    EXPECT_LT(smooth_gathered, smooth_gouraud);  // the bounce resolves what the 20 cm elements blur
    // A display that is not there is the user's to fix, before anything is computed.
    const Result bad = run(common + (dir_ / "bad_display").string() + " --display phong");
    EXPECT_EQ(bad.status, 2) << bad.output;
    EXPECT_NE(bad.output.find("--display"), std::string::npos) << bad.output;
    EXPECT_NE(bad.output.find("final_gather"), std::string::npos) << bad.output;  // the valid names are listed
    EXPECT_FALSE(fs::exists(dir_ / "bad_display"));
    // A study block with displays: a column for the display and each of its parameters, the
    // display in the method's name, and the rows found again on resuming.
    const std::string grid = "study --scene " + scene_ + " --mesher uniform:max_edge=0.2 --form-factors hemicube:resolution=32"
                             " --solver southwell:tolerance=1e-3 --display final_gather:samples=64"
                             " --display final_gather:samples=256 --out " + (dir_ / "display_grid").string();
    const Result study = run(grid);
    ASSERT_EQ(study.status, 0) << study.output;
    const auto rows = rad::readCsvRows(dir_ / "display_grid" / "study.csv");
    ASSERT_EQ(rows.size(), 2u);
    std::set<std::string> samples;
    for (const auto& row : rows) {
        EXPECT_EQ(row.at("status"), "ok") << row.at("message");
        EXPECT_EQ(row.at("method"), "uniform + hemicube + southwell + final_gather");
        EXPECT_EQ(row.at("display").rfind("final_gather:", 0), 0u) << row.at("display");
        EXPECT_GT(std::stod(row.at("display_s")), 0.0);
        samples.insert(row.at("display.samples"));
    }
    EXPECT_EQ(samples, (std::set<std::string>{"64", "256"}));
    const Result again = run(grid);
    EXPECT_NE(again.output.find("0 to run"), std::string::npos) << again.output;
}

TEST_F(Study, SolveRefusesAReferenceOfAnotherSceneVersionGivenExplicitly) {
    ASSERT_EQ(reference_result_.status, 0) << reference_result_.output;
    std::ifstream in(dir_ / "cornell_box_empty.reference.json");
    nlohmann::json reference = nlohmann::json::parse(in);
    reference["scene_hash"] = "0123456789abcdef";
    std::ofstream(dir_ / "stale.json") << reference.dump();
    const Result r = run("solve " + scene_ + " --mesher uniform:max_edge=0.2 --out " + (dir_ / "stale_out").string() +
                         " --reference " + (dir_ / "stale.json").string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("another version"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir_ / "stale_out"));
}

TEST_F(Study, ASmallGridWritesEveryColumnFiguresAndResumes) {
    ASSERT_EQ(reference_result_.status, 0) << reference_result_.output;
    const fs::path out = dir_ / "grid";
    const std::string grid = "study --scene " + scene_ +
                             " --mesher uniform:max_edge=0.2 --mesher uniform:max_edge=0.1"
                             " --form-factors hemicube:resolution=32 --form-factors montecarlo:strategy=hemisphere,samples=64"
                             " --solver southwell:tolerance=1e-3 --seeds 2 --out " + out.string();
    const Result first = run(grid);
    ASSERT_EQ(first.status, 0) << first.output;
    const auto rows = rad::readCsvRows(out / "study.csv");
    ASSERT_EQ(rows.size(), 6u);  // 2 meshes x (hemicube + Monte Carlo with 2 seeds)
    for (const auto& row : rows) {
        EXPECT_EQ(row.at("status"), "ok") << row.at("message");
        for (const char* column : {"mesher.max_edge", "form_factors.resolution", "form_factors.samples",
                                   "solver.tolerance", "elements", "wall_s", "cpu_s", "peak_memory_mb", "iterations",
                                   "residual", "worst", "worst_name", "face_max", "worst_face", "surface_max",
                                   "surface_mean", "probe_l1", "probe_linf"})
            EXPECT_TRUE(row.count(column)) << column;
        EXPECT_FALSE(row.at("surface_max").empty());
        EXPECT_FALSE(row.at("worst").empty());  // the worst face: the test's reference has faces
        EXPECT_EQ(row.at("worst"), row.at("face_max"));
        EXPECT_GE(std::stod(row.at("face_max")), std::stod(row.at("surface_max")) - 1e-12);
        EXPECT_GT(std::stod(row.at("peak_memory_mb")), 1.0);
        EXPECT_GT(std::stod(row.at("wall_s")), 0.0);
    }
    // The two seeds of a Monte Carlo configuration give different errors.
    std::set<std::string> monte_carlo_errors;
    for (const auto& row : rows)
        if (row.at("method").rfind("uniform + montecarlo", 0) == 0 && row.at("mesher.max_edge") == "0.2")
            monte_carlo_errors.insert(row.at("surface_max"));
    EXPECT_EQ(monte_carlo_errors.size(), 2u);
    for (const char* figure : {"pareto.png", "pareto_probes.png", "error_vs_elements.png"}) {
        const Picture p = look(out / figure);
        EXPECT_EQ(p.width, 1280) << figure;
        EXPECT_GT(p.ink, 0.02) << figure;  // axes, text and points
        EXPECT_LT(p.ink, 0.5) << figure;   // on a white background
        EXPECT_GT(p.colours, 6u) << figure;
    }
    std::ifstream md(out / "study.md");
    std::stringstream report;
    report << md.rdbuf();
    EXPECT_NE(report.str().find("Pareto-optimal"), std::string::npos);
    EXPECT_NE(report.str().find("| 10.0% |"), std::string::npos);
    // Resumed: nothing left to run.
    const Result again = run(grid);
    ASSERT_EQ(again.status, 0) << again.output;
    EXPECT_NE(again.output.find("6 already in"), std::string::npos) << again.output;
    EXPECT_NE(again.output.find("0 to run"), std::string::npos) << again.output;
}

TEST_F(Study, ARunOverItsBudgetIsReportedInItsRowAndTheStudyGoesOn) {
    ASSERT_EQ(reference_result_.status, 0) << reference_result_.output;
    const fs::path out = dir_ / "budget";
    // Exact form factors at ~15,000 elements take minutes on any machine; the coarse hemicube run
    // takes a fraction of a second (a few under AddressSanitizer on a loaded machine).
    const Result r = run("study --scene " + scene_ +
                         " --mesher uniform:max_edge=0.2 --mesher uniform:max_edge=0.01 --form-factors exact"
                         " --form-factors hemicube:resolution=32 --solver southwell:tolerance=1e-3 --budget 15 --out " +
                         out.string());
    ASSERT_EQ(r.status, 0) << r.output;
    const auto rows = rad::readCsvRows(out / "study.csv");
    ASSERT_EQ(rows.size(), 4u);
    int timeouts = 0;
    for (const auto& row : rows) {
        if (row.at("mesher.max_edge") == "0.01" && row.at("form_factors").rfind("exact", 0) == 0) {
            EXPECT_EQ(row.at("status"), "timeout");
            EXPECT_NE(row.at("message").find("budget"), std::string::npos);
            ++timeouts;
        }
        if (row.at("mesher.max_edge") == "0.2") {
            EXPECT_EQ(row.at("status"), "ok") << row.at("message");
        }
    }
    EXPECT_EQ(timeouts, 1);
    EXPECT_TRUE(fs::exists(out / "pareto.png"));
}

TEST_F(Study, BadStudyFilesAreOneLineErrorsWithTheirLine) {
    const fs::path file = dir_ / "bad.json";
    std::ofstream(file) << "{\n  \"scene\": \"cornell_box_empty.json\",\n  \"blocks\": [{\"mesher\": \"uniform\"}],\n"
                           "  \"colour\": 1\n}\n";
    Result r = run("study " + file.string() + " --out " + (dir_ / "bad_out").string());
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find(file.string() + ":4: unknown key \"colour\""), std::string::npos) << r.output;
    std::ofstream(file) << "{\n  \"scene\": \"cornell_box_empty.json\",\n  \"blocks\": [{\"solver\": \"sauthwell\"}]\n}\n";
    r = run("study " + file.string() + " --out " + (dir_ / "bad_out").string());
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find("sauthwell"), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

// Ctrl-C during a solve: the run stops within a second or two (the form-factor rows check the
// cancel token), exits 130 and leaves neither the output folder nor its partial twin.
TEST_F(Study, InterruptedSolveExits130AndLeavesNothing) {
    const fs::path out = dir_ / "interrupted";
    // A solve this size takes many minutes if the signal is ignored.
    const Interrupted run = interruptAfter({"solve", scene_, "--mesher", "uniform:max_edge=0.01", "--form-factors",
                                            "exact", "--out", out.string(), "--quiet"},
                                           std::chrono::seconds(2));
    ASSERT_NE(run.status, -1) << "the solve did not stop within a minute of SIGINT";
    EXPECT_EQ(run.status, 130);
    EXPECT_FALSE(fs::exists(out));
    for (const auto& entry : fs::directory_iterator(dir_))
        EXPECT_EQ(entry.path().filename().string().find(".interrupted.partial"), std::string::npos) << entry.path();
}

// Ctrl-C during `radiosity lesson`: the runner's cancel token (RunnerOptions::cancel) stops the
// step being measured within about a second, exit 130, and the output folder it made is gone.
TEST_F(Study, InterruptedLessonExits130AndLeavesNothing) {
    const fs::path out = dir_ / "interrupted_lesson";
    const Interrupted run = interruptAfter({"lesson", std::string(RAD_SOURCE_DIR) + "/lessons/08_form_factor_cost",
                                            "--out", out.string()},
                                           std::chrono::milliseconds(1500));  // of its 12 s
    ASSERT_NE(run.status, -1) << "the lesson did not stop within a minute of SIGINT";
    EXPECT_EQ(run.status, 130);
    EXPECT_LT(run.seconds, 3.0) << "the lesson took " << run.seconds << " s to stop";  // the stop, then the exit (ASan: its leak check)
    EXPECT_FALSE(fs::exists(out));
}

// The Cornell box in millimetres with the old default mesh (max_edge 0.1 units; the default now
// follows the scene, tests/test_real_scenes.cpp): refused at once, before meshing, with the
// predicted size and a max_edge that fits (it used to be killed for memory after minutes).
TEST_F(Study, AMeshThatCannotFitIsRefusedBeforeItIsBuilt) {
    std::ifstream in(fs::path(RAD_SOURCE_DIR) / "scenes/cornell_box/cornell_box.obj");
    std::ofstream out(dir_ / "cornell_mm.obj");
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("v ", 0) == 0) {
            std::istringstream fields(line.substr(2));
            double x, y, z;
            fields >> x >> y >> z;
            out << "v " << 1000 * x << ' ' << 1000 * y << ' ' << 1000 * z << '\n';
        } else {
            out << line << '\n';
        }
    }
    out.close();
    fs::copy_file(fs::path(RAD_SOURCE_DIR) / "scenes/cornell_box/cornell_box.mtl", dir_ / "cornell_box.mtl",
                  fs::copy_options::overwrite_existing);
    for (const char* command : {"info", "solve"}) {
        const auto start = std::chrono::steady_clock::now();
        const Result r = run(std::string(command) + " " + (dir_ / "cornell_mm.obj").string() + " --mesher uniform:max_edge=0.1" +
                             (std::string(command) == "solve" ? " --out " + (dir_ / "mm_out").string() : ""));
        EXPECT_EQ(r.status, 2) << command << ": " << r.output;
        // info: the mesh alone does not fit; solve: its dense form-factor matrix does not either.
        EXPECT_NE(r.output.find(std::string(command) == "info" ? "would make about 2.85e+08 elements"
                                                               : "284519998 elements need"),
                  std::string::npos)
            << r.output;
        EXPECT_NE(r.output.find("max_edge="), std::string::npos) << r.output;
        EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
        EXPECT_FALSE(fs::exists(dir_ / "mm_out"));
    }
}
