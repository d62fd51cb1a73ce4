// bench_export: `radiosity export` of a big solution with its snapshots (issue 27's targets).
// The Cornell box at uniform max_edge 0.0075 (51,522 elements) solved by stochastic_jacobi (no
// F stored) for 19 iterations with a snapshot of every one (20 snapshots: 0..19), then, each a
// whole process timed from outside, best of three:
//   baseline   `radiosity export OUT FILE.glb` (the final solution alone: the solve folder read,
//              the mesh rebuilt, one frame baked and written);
//   measured   `radiosity export OUT FILE.glb --iterations all` (the 20 snapshots);
// and the same to FILE.html. Prints the seconds, their ratio to the baseline, and the bytes per
// element per snapshot beyond the geometry: (size with 20 frames - size with 1) / (elements x 19).
// Targets: the 20-snapshot glb in <= 2 s, <= 40 bytes per element per snapshot. Exit 1 when missed.
// Then the page's frame rate orbiting the Cornell box at about 4,000 elements (uniform max_edge
// 0.027, stochastic_jacobi), as the page measures it (#benchmark=120: 120 frames of a full orbit,
// each finished by a pixel read back) in headless Chromium with software WebGL: target >= 30 fps
// (printed, not judged in the exit status when Chromium is not installed).
//   bench_export [--work DIR]
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <cstring>
#include <filesystem>
#include <string>

#include "bench_process.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
    fs::path work = fs::temp_directory_path() / ("bench_export_" + std::to_string(::getpid()));
    for (int k = 1; k + 1 < argc; ++k)
        if (std::strcmp(argv[k], "--work") == 0) work = argv[k + 1];
    const auto radiosity = rad::bench::radiosityBeside(argv[0]);
    if (!radiosity) {
        std::fprintf(stderr, "bench_export: no radiosity beside this program\n");
        return 2;
    }
    fs::remove_all(work);
    fs::create_directories(work);
    const std::string scene = std::string(RAD_SOURCE_DIR) + "/scenes/cornell_box/cornell_box.json";
    const rad::bench::Process solve = rad::bench::runSolve(
        *radiosity,
        {scene, "--mesher", "uniform:max_edge=0.0075", "--solver", "stochastic_jacobi:max_iterations=19", "--snapshot-every", "1",
         "--reference", "none"},
        work);
    if (!solve.ok) {
        std::fprintf(stderr, "bench_export: the solve failed: %s\n", solve.failure.c_str());
        return 2;
    }
    const fs::path out = work / "out";
    std::size_t snapshots = 0;
    for (const auto& entry : fs::directory_iterator(out / "snapshots")) snapshots += entry.path().extension() == ".vtp";
    const long elements = solve.report.value("elements", 0L);
    std::printf("solved: %ld elements, %zu snapshots, %.2f s\n", elements, snapshots, solve.wall);

    // Best of three whole processes.
    auto best = [&](const fs::path& file, std::vector<std::string> extra) {
        double seconds = 1e300;
        for (int run = 0; run < 3; ++run) {
            std::vector<std::string> args{"export", out.string(), file.string(), "--quiet"};
            args.insert(args.end(), extra.begin(), extra.end());
            const rad::bench::Process p = rad::bench::runProgram(*radiosity, args, work / "export_log.txt");
            if (!p.ok) {
                std::fprintf(stderr, "bench_export: %s failed: %s\n", file.c_str(), p.failure.c_str());
                std::exit(2);
            }
            seconds = std::min(seconds, p.wall);
        }
        return seconds;
    };
    const double one = best(work / "one.glb", {});
    const double all = best(work / "all.glb", {"--iterations", "all"});
    const double page = best(work / "all.html", {});
    const double one_size = double(fs::file_size(work / "one.glb")), all_size = double(fs::file_size(work / "all.glb"));
    const double per_element = (all_size - one_size) / (double(elements) * double(snapshots - 1));
    std::printf("export glb, final solution only (baseline): %.3f s, %.0f bytes\n", one, one_size);
    std::printf("export glb, %zu snapshots: %.3f s (%.2fx the baseline; target <= 2 s: %s), %.0f bytes\n", snapshots, all,
                all / one, all <= 2.0 ? "met" : "MISSED", all_size);
    std::printf("bytes per element per snapshot beyond the geometry: %.2f (target <= 40: %s)\n", per_element,
                per_element <= 40.0 ? "met" : "MISSED");
    std::printf("export html, %zu snapshots: %.3f s (%.2fx the baseline), %.0f bytes\n", snapshots, page, page / one,
                double(fs::file_size(work / "all.html")));
    // The page's frame rate at about 4,000 elements.
    bool fps_met = true;
    const fs::path four_k = work / "four_k";
    fs::create_directories(four_k);
    const rad::bench::Process small = rad::bench::runSolve(
        *radiosity, {scene, "--mesher", "uniform:max_edge=0.027", "--solver", "stochastic_jacobi"}, four_k);
    if (!small.ok || std::system("command -v chromium >/dev/null 2>&1") != 0) {
        std::printf("page frame rate: not measured (%s)\n", small.ok ? "no chromium" : small.failure.c_str());
    } else {
        const fs::path page_file = work / "four_k.html", dom = work / "four_k_dom.html";
        rad::bench::runProgram(*radiosity, {"export", (four_k / "out").string(), page_file.string(), "--quiet"},
                               work / "export_log.txt");
        const std::string command = "timeout 120 chromium --headless --no-sandbox --use-angle=swiftshader "
                                    "--enable-unsafe-swiftshader --window-size=1000,640 --dump-dom 'file://" +
                                    page_file.string() + "#benchmark=120' 2>/dev/null >" + dom.string();
        double fps = 0.0;
        if (std::system(command.c_str()) == 0) {
            std::ifstream in(dom);
            const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            const std::size_t at = text.find("data-fps=\"");
            if (at != std::string::npos) fps = std::strtod(text.c_str() + at + 10, nullptr);
        }
        fps_met = fps >= 30.0;
        std::printf("page frame rate orbiting %ld elements: %.1f fps (target >= 30: %s)\n",
                    small.report.value("elements", 0L), fps, fps_met ? "met" : "MISSED");
    }
    fs::remove_all(work);
    return all <= 2.0 && per_element <= 40.0 && snapshots >= 20 && fps_met ? 0 : 1;
}
