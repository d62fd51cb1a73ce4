// Lucy's box at scale (issue 14, point 8): the whole `radiosity solve` process (fork, exec,
// wait: loading, the scene analysis, outputs included) on scenes/lucy_box/ (16,727 input
// triangles, 33,747 elements with its pipeline's uniform:max_edge=0.2) with the methods that
// store no dense form factors, against the targets: within 2 minutes and 4 GB. The error is
// run.json's, against scenes/lucy_box/reference.json (path traced).
//
// Baseline, measured in the same run: the teapot box (scenes/teapot_box/, 6,324 triangles) with
// the same solver and mesher; the ratio Lucy / teapot of the time says how the cost grows with
// the scene (elements 33,747 / 13,000 or so).
//
// These machines are shared: the child's cpu seconds are printed beside the wall time (cpu / 2
// is what 2 free cores would take at best); the target is judged on the wall time.
//
// Each run is killed (SIGTERM) past --limit seconds (default 300) and then reported as over
// the target with the time it had used. Peak memory is the child's maximum resident set
// (wait4's ru_maxrss), also for a run that was killed.
//
// First `radiosity info` on both scenes (loading and the whole scene analysis): target 20 s (2 s since issue 28) on
// Lucy's box; measured 17.6 s wall (32.5 s cpu) at load 1.6, 2026-12-16.
//
//   bench_real_scenes [--threads N] [--limit S] [--only info|stochastic_jacobi|hierarchical|...|memory|first-frame|fps]
//
// Measured 2026-12-16, --threads 2 on the shared 2-core machine (4 engineers building; cpu is the
// load-free figure): stochastic_jacobi 78.5 s wall, 41.8 s cpu, 324 MB, worst surface 0.59%, mean
// 0.30% (PASS; teapot 1.5 s); stochastic_shooting 88.6 s, 45.2 s cpu, 324 MB, worst 1.29% (PASS);
// hierarchical --mesher none killed at 240 s (124.7 s cpu, 502 MB; teapot 51 s wall, 15 s cpu,
// worst 2.6%): FAIL. Where the time goes: for the stochastic solvers nearly all of it is the
// occlusion analysis of the mesh (core/occlusion.cpp, asked for by Driver::effects() for the
// visibility decision: 224 million facing element pairs over 33,343 polygons, 53-86 s here) while
// their solve takes 0.4-1.7 s; for hierarchical, its initial links (solvers/hierarchical.cpp,
// init: makeLink for every ordered pair of the 33,343 roots, 1.1e9 pairs, on one thread; the
// teapot's 6,325 roots make 4e7) after the same analysis.
// After the analysis lost its per-pair atomics (commit 3ef0170), plain `radiosity solve
// scenes/lucy_box/lucy_box.json --solver stochastic_jacobi --threads 2`, one run each at load 5-6,
// the previous build in the same minutes: 41.3 s wall, 32.8 s cpu (was 73.7 s, 48.0 s), the same
// run.json effects block and elements.csv. The analysis still runs for these solvers only for
// the effects block's visibility line, whose counts ("N of M facing element pairs may be
// blocked") need the whole table: an early exit at the first blocked pair would change it.
//
// Last, the sandbox on Lucy's box (issue 14: "stays above 20 fps while solving on llvmpipe"):
// radiosity-sandbox --benchmark-fps under `xvfb-run -a -s "-screen 0 1600x1000x24"` (Mesa's
// llvmpipe), --mesher uniform:max_edge=0.2 (the scene's own), --benchmark-target 20, --solver stochastic_jacobi:tolerance=0,max_iterations=3000 (no dense F;
// its default tolerance stops it after 45 iterations, under a second on a free machine and
// 20 frames measured: unbounded, the solve outlasts the 300 frames). Target: 20 fps while
// solving; the idle fps of the same run (its first 60 frames, before the pipeline starts) is
// the baseline, printed with the ratio. Skipped when radiosity-sandbox is not
// built beside this program or xvfb-run is not on PATH.
// Measured 2026-12-16 on the shared 2-core machine (load 5-8): 19.3 fps while solving (idle
// 51.7, ratio 0.37) and 24.7 (idle 34.4, ratio 0.72).
//
// Besides the whole process, the stages of Lucy's box are timed in this process (loading,
// meshing, the occlusion analysis of the mesh that the `effects` decision needs) so that a slow
// run says where its time goes.
//
// Issue 28 (simulate only what a scene calls for, at the cost of what it calls for): the scene
// analysis (run.json's times_s.analysis: the effects decisions, whose visibility question now
// stops at the first blocked pair) must not be the larger part of a solve. Targets, whole
// processes: Lucy's box with stochastic_jacobi, analysis <= 10% of the solve's time and the whole
// `radiosity solve` <= 2 s; `radiosity info` on Lucy's box <= 2 s; the teapot box's analysis <=
// 0.2 s; and (--only memory) a generated box with a UV sphere of 100,500 triangles (about 100k,
// --mesher none), the analysis' memory <= 100 MB: the peak resident size during the scene-level
// analysis above the resident size before it, in this process (an upper bound: the Embree scene
// it casts its rays in is counted too), beside `radiosity info`'s whole-process peak. Before
// (the N x N table for every solver): 1.26 GB for the table alone at 100,506 polygons.
// Measured 2026-12-24 on the shared 2-core machine, two runs each at load 11-12: info on Lucy's
// box 0.36 / 0.26 s (was 40.1 s); stochastic_jacobi on it 1.87 / 1.19 s whole (was 42.4-45.4 s),
// analysis 0.068 / 0.039 s = 5.7 / 5.4% of its solve; teapot analysis 0.007 / 0.014 s; the sphere
// box 0.19 / 0.13 s, +36.4 MB (`radiosity info` on it 13.35 s and 2.59 GB peak before, 0.56-0.79 s
// and 160 MB after); the sandbox's first frame on Lucy's box 1.20 / 1.05 s (before: after the
// 40 s analysis).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_process.h"
#include "core/driver.h"
#include "scene/scene_loader.h"

using namespace rad;
namespace fs = std::filesystem;

namespace {

const fs::path kScenes = fs::path(RAD_SOURCE_DIR) / "scenes";
constexpr double kTimeTarget = 120.0;  // s, on 2 cores
constexpr double kInfoTarget = 2.0;    // s: `radiosity info` (the scene analysis) on Lucy's box (issue 28)
constexpr double kAnalysisMemoryTarget = 100e6;  // bytes: the scene-level analysis of ~100k triangles (issue 28)
constexpr double kMemoryTarget = 4e9;  // bytes
constexpr double kFpsTarget = 20.0;    // the sandbox's frames per second while solving Lucy's box
constexpr double kFirstFrameTarget = 2.0;  // s: the sandbox's first frame showing Lucy's box (issue 28)

using Run = bench::Process;

double seconds(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// `radiosity solve SCENE ARGS... --out WORK/out --force --quiet`, killed past `limit` seconds.
Run solve(const fs::path& radiosity, const fs::path& scene, std::vector<std::string> args, int threads, double limit) {
    const fs::path work = fs::temp_directory_path() / ("bench_real_scenes." + std::to_string(getpid()));
    fs::create_directories(work);
    args.insert(args.begin(), scene.string());
    if (threads > 0) args.insert(args.end(), {"--threads", std::to_string(threads)});
    Run r = bench::runSolve(radiosity, args, work, limit);
    if (r.failure.size() > 600) r.failure = "..." + r.failure.substr(r.failure.size() - 600);
    fs::remove_all(work);
    return r;
}

std::string describe(const char* name, const Run& r) {
    char line[600];
    if (!r.ok) {
        std::snprintf(line, sizeof line, "%s: FAILED after %.1f s (cpu %.1f s), peak %.0f MB: %s", name, r.wall, r.cpu,
                      r.peak / 1e6, r.failure.c_str());
        return line;
    }
    const nlohmann::json& t = r.report["times_s"];
    const nlohmann::json e = r.report.value("error", nlohmann::json::object());
    std::snprintf(line, sizeof line,
                  "%s: %ld elements, %.1f s whole process (cpu %.1f s; mesh %.2f, form factors %.2f, solve %.2f, output %.2f; "
                  "the rest is loading and the scene analysis), peak %.0f MB, %ld iterations%s; error: worst surface "
                  "%.2f%% (%s), mean %.3f%%",
                  name, r.report.value("elements", 0L), r.wall, r.cpu, t.value("mesh", NAN), t.value("form_factors", NAN),
                  t.value("solve", NAN), t.value("output", NAN), r.peak / 1e6, r.report.value("iterations", 0L),
                  r.report.value("converged", false) ? "" : " (not converged)", 100 * e.value("surface_max", NAN),
                  e.value("worst_surface", std::string("?")).c_str(), 100 * e.value("surface_mean", NAN));
    return line;
}

// Where the time of a whole process goes before the solve: the stages in this process.
void timeStages(const fs::path& scene_file, const std::string& mesher, int threads) {
    const auto start = std::chrono::steady_clock::now();
    auto scene = std::make_shared<Scene>(loadScene(scene_file.string()));
    const double load_s = seconds(start);
    DriverOptions options;
    options.threads = threads;
    Driver driver(scene, options, RunContext{});
    driver.setMesher(chooseKernel<Mesher>(mesher, "bench"));
    const auto mesh_start = std::chrono::steady_clock::now();
    const std::size_t n = driver.mesh().size();
    const double mesh_s = seconds(mesh_start);
    const auto occlusion_start = std::chrono::steady_clock::now();
    const SceneOcclusion& occlusion = driver.sceneOcclusion();
    const double occlusion_s = seconds(occlusion_start);
    std::printf("  stages of %s, --mesher %s: load %.2f s (%zu polygons, %zu warnings), mesh %.2f s (%zu elements), "
                "scene-level occlusion analysis %.3f s (%s, %zu rays%s)\n",
                scene_file.filename().c_str(), mesher.c_str(), load_s, scene->polygons.size(), scene->warnings.size(),
                mesh_s, n, occlusion_s, occlusion.possibly_blocked ? "possibly blocked" : "nothing blocks",
                occlusion.rays, occlusion.found_by_ray ? ", found by a ray" : "");
}

// The first `name` on PATH that can be run, or nothing.
std::optional<fs::path> onPath(const char* name) {
    const char* path = std::getenv("PATH");
    std::string folders = path ? path : "";
    for (std::size_t start = 0; start <= folders.size();) {
        const std::size_t end = std::min(folders.find(':', start), folders.size());
        const fs::path candidate = fs::path(folders.substr(start, end - start)) / name;
        if (end > start && access(candidate.c_str(), X_OK) == 0) return candidate;
        start = end + 1;
    }
    return std::nullopt;
}

// radiosity-sandbox beside this program and xvfb-run on PATH; else nothing, and it says which is missing.
std::optional<std::pair<fs::path, fs::path>> sandboxUnderXvfb(const char* argv0) {
    const auto sandbox = bench::programBeside(argv0, "radiosity-sandbox");
    const auto xvfb = onPath("xvfb-run");
    if (sandbox && xvfb) return std::pair{*sandbox, *xvfb};
    std::printf("  skipped: %s not found\n", sandbox ? "xvfb-run (on PATH)" : "radiosity-sandbox (beside this program)");
    return std::nullopt;
}

// The sandbox's frame rate on Lucy's box while stochastic Jacobi runs (see the top of this
// file); true when at or above the target, or skipped.
bool sandboxFrameRate(const char* argv0, const fs::path& lucy, double limit) {
    const auto tools = sandboxUnderXvfb(argv0);
    if (!tools) return true;
    const auto& [sandbox, xvfb] = *tools;
    const fs::path log = fs::temp_directory_path() / ("bench_real_scenes_fps." + std::to_string(getpid()) + ".txt");
    const bench::Process run = bench::runProgram(
        xvfb,
        {"-a", "-s", "-screen 0 1600x1000x24", sandbox.string(), "--scene", lucy.string(), "--mesher",
         "uniform:max_edge=0.2", "--solver", "stochastic_jacobi:tolerance=0,max_iterations=3000", "--benchmark-fps",
         "--benchmark-target", "20", "--frames", "300"},
        log, limit);
    // Its one line (whatever its exit status: 1 is the target missed), and the details.
    std::ifstream said(log);
    std::string line, verdict, details;
    while (std::getline(said, line)) {
        if (line.rfind("fps while solving:", 0) == 0) verdict = line;
        if (line.rfind("benchmark-fps:", 0) == 0) details = line;
    }
    fs::remove(log);
    double fps = 0, idle = 0, ratio = 0;
    if (std::sscanf(verdict.c_str(), "fps while solving: %lf (target %*f), idle: %lf, ratio to idle: %lf", &fps, &idle,
                    &ratio) != 3) {
        std::printf("  lucy_box: FAILED after %.1f s, no frame rate line: %s\n", run.wall,
                    run.failure.empty() ? "(no output)" : run.failure.c_str());
        return false;
    }
    const bool ok = fps >= kFpsTarget;
    std::printf("  lucy_box: %.1f fps while solving (target >= %.0f), idle %.1f fps in the same run, ratio %.2f; %.1f s "
                "whole run %s\n  (%s)\n",
                fps, kFpsTarget, idle, ratio, run.wall, ok ? "PASS" : "FAIL", details.c_str());
    return ok;
}

// The sandbox's first frame showing Lucy's box (issue 28): seconds from its start (the scene
// loaded) to the first frame whose scene view has the mesh, --first-scene-screenshot's JSON;
// the scene analysis and the solve go on after it. True when within the target, or skipped.
bool sandboxFirstFrame(const char* argv0, const fs::path& lucy, double limit) {
    const auto tools = sandboxUnderXvfb(argv0);
    if (!tools) return true;
    const auto& [sandbox, xvfb] = *tools;
    const fs::path folder = fs::temp_directory_path() / ("bench_real_scenes_first." + std::to_string(getpid()));
    fs::create_directories(folder);
    // Its script times out once the first frame is written (the PNG is all this needs).
    const bench::Process run = bench::runProgram(
        xvfb,
        {"-a", "-s", "-screen 0 1600x1000x24", sandbox.string(), "--scene", lucy.string(), "--solver",
         "stochastic_jacobi", "--no-error", "--first-scene-screenshot", (folder / "first.png").string(), "--frames", "0",
         "--timeout", "20"},
        folder / "log.txt", limit);
    nlohmann::json state;
    try {
        std::ifstream in(folder / "first.json");
        state = nlohmann::json::parse(in);
    } catch (const std::exception&) {
        std::printf("  lucy_box: FAILED after %.1f s, no first-frame state: %s\n", run.wall,
                    run.failure.empty() ? "(no output)" : run.failure.c_str());
        fs::remove_all(folder);
        return false;
    }
    fs::remove_all(folder);
    const double first = state.value("first_scene_frame_s", -1.0);
    const nlohmann::json& a = state["pipelines"][0];
    const bool ok = first >= 0 && first <= kFirstFrameTarget;
    std::printf("  lucy_box: first frame showing the scene (%ld elements) %.2f s after the sandbox started (target <= "
                "%.0f s) %s; then: stage '%s', iteration %ld, effects known: %s\n",
                a.value("scene_view_elements", 0L), first, kFirstFrameTarget, ok ? "PASS" : "FAIL",
                a.value("stage", std::string()).c_str(), a.value("iteration", 0L),
                a.value("effects_known", false) ? "yes" : "no");
    return ok;
}

struct Case {
    const char* solver;
    std::vector<std::string> args;  // beyond --solver
    const char* mesher_for_stages;   // the mesher the run uses (for the in-process stage timers)
    // Issue 28's targets for this case (0: none): the whole process on Lucy's box, the analysis
    // as a share of the solve there, the teapot box's analysis.
    double whole_s = 0, analysis_share = 0, teapot_analysis_s = 0;
};

// Issue 28's figures of one case (see the top of this file); true when its targets hold.
bool analysisTargets(const Case& c, const Run& teapot, const Run& lucy) {
    if (c.whole_s <= 0) return true;
    auto time = [](const Run& r, const char* key) { return r.ok ? r.report["times_s"].value(key, NAN) : NAN; };
    const double analysis = time(lucy, "analysis"), solve = time(lucy, "solve"), teapot_analysis = time(teapot, "analysis");
    const double share = analysis / solve;
    const bool whole_ok = lucy.ok && lucy.wall <= c.whole_s, share_ok = share <= c.analysis_share,
               teapot_ok = teapot_analysis <= c.teapot_analysis_s;
    std::printf("  issue 28: lucy_box analysis %.3f s = %.1f%% of its solve's %.2f s (target <= %.0f%%) %s; whole "
                "process %.2f s (target <= %.0f s) %s; teapot_box analysis %.3f s (target <= %.1f s) %s\n",
                analysis, 100 * share, solve, 100 * c.analysis_share, share_ok ? "PASS" : "FAIL", lucy.wall, c.whole_s,
                whole_ok ? "PASS" : "FAIL", teapot_analysis, c.teapot_analysis_s, teapot_ok ? "PASS" : "FAIL");
    return whole_ok && share_ok && teapot_ok;
}

// A closed box [-1, 1]^3 (inward walls, rho 0.5, a 0.6 x 0.6 light under the ceiling) around a
// UV sphere of radius 0.5 (outward, `slices` x `stacks`: 2 slices (stacks - 1) triangles), as
// OBJ + MTL + scene file in `folder`; returns the scene file. The sphere blocks floor to ceiling.
fs::path writeSphereBox(const fs::path& folder, int slices, int stacks) {
    fs::create_directories(folder);
    std::ofstream mtl(folder / "sphere_box.mtl");
    mtl << "newmtl white\nKd 0.5 0.5 0.5\n";
    std::ofstream obj(folder / "sphere_box.obj");
    obj << "mtllib sphere_box.mtl\nusemtl white\n";
    long vertices = 0;
    auto quad = [&](Vec3 o, Vec3 u, Vec3 v) {  // counter-clockwise about u x v (its front)
        for (const Vec3& p : {o, o + u, o + u + v, o + v}) obj << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
        obj << "f " << vertices + 1 << ' ' << vertices + 2 << ' ' << vertices + 3 << ' ' << vertices + 4 << '\n';
        vertices += 4;
    };
    quad({-1, -1, -1}, {0, 0, 2}, {2, 0, 0});  // floor, +y
    quad({-1, 1, -1}, {2, 0, 0}, {0, 0, 2});   // ceiling, -y
    quad({-1, -1, -1}, {0, 2, 0}, {0, 0, 2});  // x = -1, +x
    quad({1, -1, -1}, {0, 0, 2}, {0, 2, 0});   // x = 1, -x
    quad({-1, -1, -1}, {2, 0, 0}, {0, 2, 0});  // z = -1, +z
    quad({-1, -1, 1}, {0, 2, 0}, {2, 0, 0});   // z = 1, -z
    // The sphere: the poles, then rings 1 .. stacks - 1 of `slices` points each (polar angle pi i / stacks).
    const long first = vertices + 1;
    obj << "v 0 0.5 0\nv 0 -0.5 0\n";
    for (int i = 1; i < stacks; ++i)
        for (int j = 0; j < slices; ++j) {
            const double theta = M_PI * i / stacks, phi = 2 * M_PI * j / slices;
            obj << "v " << 0.5 * std::sin(theta) * std::cos(phi) << ' ' << 0.5 * std::cos(theta) << ' '
                << 0.5 * std::sin(theta) * std::sin(phi) << '\n';
        }
    auto at = [&](int i, int j) { return first + 2 + long(i - 1) * slices + (j % slices); };  // ring i >= 1
    for (int j = 0; j < slices; ++j) {  // outward: (i, j), (i, j + 1), (i + 1, j + 1), (i + 1, j)
        obj << "f " << first << ' ' << at(1, j + 1) << ' ' << at(1, j) << '\n';
        obj << "f " << at(stacks - 1, j) << ' ' << at(stacks - 1, j + 1) << ' ' << first + 1 << '\n';
        for (int i = 1; i + 1 < stacks; ++i) {
            obj << "f " << at(i, j) << ' ' << at(i, j + 1) << ' ' << at(i + 1, j + 1) << '\n';
            obj << "f " << at(i, j) << ' ' << at(i + 1, j + 1) << ' ' << at(i + 1, j) << '\n';
        }
    }
    const fs::path scene = folder / "sphere_box.json";
    std::ofstream json(scene);
    json << R"({"description": "bench_real_scenes: a box around a UV sphere", "obj": "sphere_box.obj",
  "surfaces": [{"name": "light", "reflectance": 0, "emitted_radiosity": 1,
                "polygons": [[[-0.3, 0.98, -0.3], [0.3, 0.98, -0.3], [0.3, 0.98, 0.3], [-0.3, 0.98, 0.3]]]}],
  "pipeline": {"mesher": {"kernel": "none"}}}
)";
    return scene;
}

double residentBytes() {  // VmRSS now
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
        if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.c_str() + 6) * 1024.0;
    return 0.0;
}

// The 100k-triangle scene's analysis memory, in this process and as `radiosity info`'s peak.
bool analysisMemory(const fs::path& radiosity, double limit) {
    const fs::path folder = fs::temp_directory_path() / ("bench_real_scenes_sphere." + std::to_string(getpid()));
    const fs::path file = writeSphereBox(folder, 250, 202);
    auto scene = std::make_shared<Scene>(loadScene(file.string()));
    Driver driver(scene, DriverOptions{}, RunContext{});
    driver.setMesher(chooseKernel<Mesher>("none", "bench"));
    const std::size_t n = driver.mesh().size();
    const double before = residentBytes();
    const auto start = std::chrono::steady_clock::now();
    const SceneOcclusion& answer = driver.sceneOcclusion();
    const double analysis_s = seconds(start);
    const double grown = peakMemoryBytes() - before, own = driver.occlusion().bytes();
    const bench::Process info = bench::runProgram(radiosity, {"info", file.string()}, folder / "info.txt", limit);
    fs::remove_all(folder);
    const bool ok = grown <= kAnalysisMemoryTarget && answer.possibly_blocked && info.ok;
    std::printf("  sphere_box, %zu polygons (--mesher none): scene-level analysis %.3f s (%s%s), %.1f MB above the "
                "resident size before it (target <= %.0f MB; the analysis' own %.1f MB, the rest the rays' Embree "
                "scene) %s; the N x N table would be %.0f MB\n  `radiosity info` on it: %.2f s wall, %.2f s cpu, peak "
                "%.0f MB%s\n",
                n, analysis_s, answer.possibly_blocked ? "possibly blocked" : "nothing blocks",
                answer.found_by_ray ? ", found by a ray" : "", grown / 1e6, kAnalysisMemoryTarget / 1e6, own / 1e6,
                ok ? "PASS" : "FAIL", double(n) * double(n) / 8 / 1e6, info.wall, info.cpu, info.peak / 1e6,
                info.ok ? "" : (" (" + info.failure + ")").c_str());
    return ok;
}

}  // namespace

int main(int argc, char** argv) {
    int threads = 0;
    double limit = 300.0;
    std::string only;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (k + 1 >= argc) {
            std::fprintf(stderr, "bench_real_scenes: %s needs a value\n", a.c_str());
            return 2;
        }
        const char* v = argv[++k];
        if (a == "--threads") threads = std::atoi(v);
        else if (a == "--limit") limit = std::atof(v);
        else if (a == "--only") only = v;
        else {
            std::fprintf(stderr, "bench_real_scenes: unknown option %s\n", a.c_str());
            return 2;
        }
    }
    const auto radiosity = bench::radiosityBeside(argv[0]);
    if (!radiosity) {
        std::fprintf(stderr, "bench_real_scenes: radiosity: not found beside this program (build the `radiosity` target too)\n");
        return 1;
    }
    const fs::path lucy = kScenes / "lucy_box" / "lucy_box.json", teapot = kScenes / "teapot_box" / "teapot_box.json";
    const std::vector<Case> cases = {
        {"stochastic_jacobi", {"--solver", "stochastic_jacobi"}, "uniform:max_edge=0.2", 2.0, 0.10, 0.2},
        {"stochastic_shooting", {"--solver", "stochastic_shooting"}, "uniform:max_edge=0.2"},
        {"hierarchical", {"--solver", "hierarchical", "--mesher", "none"}, "none"},
    };
    bool pass = true;
    try {
        // `radiosity info`: loading and the whole scene analysis (occlusion included), teapot box as the baseline.
        if (only.empty() || only == "info") {
            std::printf("== radiosity info\n");
            const fs::path work = fs::temp_directory_path() / ("bench_real_scenes_info." + std::to_string(getpid()));
            fs::create_directories(work);
            auto info = [&](const fs::path& scene) {  // (info has no --threads: every core)
                return bench::runProgram(*radiosity, {"info", scene.string()}, work / "info.txt", limit);
            };
            const bench::Process base = info(teapot), run = info(lucy);
            fs::remove_all(work);
            std::printf("  baseline teapot_box: %.2f s wall, %.2f s cpu%s\n", base.wall, base.cpu,
                        base.ok ? "" : (" (" + base.failure + ")").c_str());
            const bool ok = run.ok && run.wall <= kInfoTarget;
            std::printf("  lucy_box: %.2f s wall, %.2f s cpu (target <= %.0f s), %.1fx the teapot box's time %s%s\n",
                        run.wall, run.cpu, kInfoTarget, base.wall > 0 ? run.wall / base.wall : NAN, ok ? "PASS" : "FAIL",
                        run.ok ? "" : (" (" + run.failure + ")").c_str());
            pass &= ok;
        }
        for (const Case& c : cases) {
            if (!only.empty() && only != c.solver) continue;
            std::printf("== --solver %s%s\n", c.solver, c.args.size() > 2 ? " --mesher none" : "");
            const Run base = solve(*radiosity, teapot, c.args, threads, limit);
            std::printf("  baseline %s\n", describe("teapot_box", base).c_str());
            const Run run = solve(*radiosity, lucy, c.args, threads, limit);
            std::printf("  %s\n", describe("lucy_box", run).c_str());
            const bool ok = run.ok && run.wall <= kTimeTarget && run.peak <= kMemoryTarget;
            std::printf("  lucy_box: %.1f s (target <= %.0f s), %.2f GB (target <= %.0f GB); %.2fx the teapot box's time, "
                        "%.2fx its memory %s\n",
                        run.wall, kTimeTarget, run.peak / 1e9, kMemoryTarget / 1e9,
                        base.wall > 0 ? run.wall / base.wall : NAN, base.peak > 0 ? run.peak / base.peak : NAN,
                        ok ? "PASS" : "FAIL");
            if (!ok || run.wall > 0.5 * kTimeTarget) timeStages(lucy, c.mesher_for_stages, threads);
            pass &= ok;
            pass &= analysisTargets(c, base, run);
        }
        if (only.empty() || only == "memory") {
            std::printf("== the scene analysis' memory on ~100k triangles\n");
            pass &= analysisMemory(*radiosity, limit);
        }
        if (only.empty() || only == "first-frame") {
            std::printf("== radiosity-sandbox: the first frame\n");
            pass &= sandboxFirstFrame(argv[0], lucy, 120.0);
        }
        if (only.empty() || only == "fps") {
            std::printf("== radiosity-sandbox --benchmark-fps\n");
            pass &= sandboxFrameRate(argv[0], lucy, std::max(limit, 600.0));  // loading and the analysis: 2-4 min
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_real_scenes: %s\n", e.what());
        return 1;
    }
    std::printf("%s\n", pass ? "PASS" : "FAIL");
    return pass ? 0 : 1;
}
