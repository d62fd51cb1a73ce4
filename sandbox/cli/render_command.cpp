#include "cli/render_command.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#include "cli/interrupt.h"
#include "cli/progress.h"
#include "cli/solve_folder.h"
#include "core/display.h"
#include "core/driver.h"
#include "core/random.h"
#include "io/output.h"
#include "lessons/render.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;

namespace rad::cli {

namespace {

// "a,b,c,..." as exactly `count` numbers, or a UserError naming the option.
std::vector<double> numbers(const std::string& text, std::size_t count, const std::string& option) {
    std::vector<double> out;
    std::stringstream in(text);
    std::string field;
    while (std::getline(in, field, ',')) {
        char* end = nullptr;
        const double v = std::strtod(field.c_str(), &end);
        if (field.empty() || end != field.c_str() + field.size() || !std::isfinite(v))
            throw UserError(option + ": '" + field + "' is not a number (expected " + std::to_string(count) +
                            " numbers separated by commas)");
        out.push_back(v);
    }
    if (out.size() != count)
        throw UserError(option + ": expected " + std::to_string(count) + " numbers separated by commas, got " +
                        std::to_string(out.size()));
    return out;
}

void parseSize(const std::string& text, int& width, int& height) {
    const auto x = text.find('x');
    auto whole = [&](const std::string& part) {
        char* end = nullptr;
        const long v = std::strtol(part.c_str(), &end, 10);
        if (part.empty() || end != part.c_str() + part.size() || v < 1 || v > 16384)
            throw UserError("--size: '" + text + "' is not WxH with W and H whole numbers from 1 to 16384");
        return int(v);
    };
    if (x == std::string::npos) throw UserError("--size: '" + text + "' is not WxH (e.g. 640x480)");
    width = whole(text.substr(0, x));
    height = whole(text.substr(x + 1));
}

std::string fullSpec(const DisplayChoice& choice) {
    std::string spec = choice.entry->name;
    char separator = ':';
    for (const auto& entry : choice.params.values()) {
        spec += separator + entry.first + "=" + toString(entry.second);
        separator = ',';
    }
    return spec;
}

}  // namespace

void addRenderOptions(CLI::App& command, RenderOptions& options) {
    command.add_option("folder", options.folder, "a `radiosity solve` output folder")->required();
    command.add_option("--display", options.display,
                       "display kernel NAME[:key=value,...]: flat, gouraud (default), final_gather (see `radiosity kernels`)");
    command.add_option("--camera", options.camera, "camera position and look-at point: px,py,pz,lx,ly,lz (default: the scene's)");
    command.add_option("--size", options.size, "image size WxH (default 640x480)");
    command.add_option("--out", options.out, "PNG file (default FOLDER/render.png)");
    command.add_option("--aa", options.aa, "N: N x N rays per pixel (default 1 for final_gather, 3 otherwise)")
        ->check(CLI::Range(1, 16));
    command.add_option("--seed", options.seed, "seed of a random display (the same seed gives the same image)");
    command.add_option("--threads", options.threads, "threads (default: every core)")->check(CLI::Range(0, 1024));
    command.add_flag("--quiet", options.quiet, "no progress or summary on stderr");
}

int runRenderCommand(const RenderOptions& options) {
    const fs::path folder = options.folder;
    if (!fs::is_directory(folder)) throw UserError(folder.string() + ": no such folder");
    const DisplayChoice display_choice = chooseDisplay(options.display, "--display");
    int width = 0, height = 0;
    parseSize(options.size, width, height);
    const fs::path out = options.out.empty() ? folder / "render.png" : fs::path(options.out);
    if (out.has_parent_path() && !fs::is_directory(out.parent_path()))
        throw UserError(out.parent_path().string() + ": no such folder for --out");
    std::optional<Camera> camera_given;
    if (!options.camera.empty()) {
        const std::vector<double> v = numbers(options.camera, 6, "--camera");
        Camera c;
        c.position = Vec3(v[0], v[1], v[2]);
        c.look_at = Vec3(v[3], v[4], v[5]);
        if (glm::length(c.look_at - c.position) <= 0.0) throw UserError("--camera: the position and the look-at point are the same");
        const Vec3 forward = glm::normalize(c.look_at - c.position);
        if (std::abs(forward.y) > 0.999) c.up = Vec3(0, 0, 1);  // looking straight up or down
        camera_given = c;
    }

    ProgressLine progress(options.quiet);
    const RunContext context = commandContext(progress, options.seed, options.threads, options.quiet);
    const SolveFolder solved = loadSolveFolder(folder, context, options.seed, options.threads);
    const Scene* scene = solved.scene.get();
    const Mesh& mesh = solved.mesh;
    const std::vector<Rgb>& radiosity = solved.radiosity;

    lessons::RenderSettings settings;
    settings.width = width;
    settings.height = height;
    settings.rays_per_axis = options.aa > 0 ? options.aa : display_choice.entry->name == "final_gather" ? 1 : 3;
    settings.camera = camera_given ? *camera_given : scene->camera ? *scene->camera : lessons::defaultCamera(mesh);
    const double exposure = lessons::automaticExposure(mesh);

    std::unique_ptr<Display> display = display_choice.create();
    tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
    const auto prepare_start = std::chrono::steady_clock::now();
    arena.execute([&] { display->prepare(mesh, radiosity, context); });
    lessons::SceneRenderer renderer(mesh);
    const auto render_start = std::chrono::steady_clock::now();
    const std::uint64_t total = std::uint64_t(width) * std::uint64_t(height) * std::uint64_t(settings.rays_per_axis) *
                                std::uint64_t(settings.rays_per_axis);
    std::atomic<std::uint64_t> shaded{0};
    fig::Image image;
    arena.execute([&] {
        image = renderer.render(settings, [&](long element, const Vec3& point, std::uint64_t) {
            const std::uint64_t done = shaded.fetch_add(1, std::memory_order_relaxed) + 1;
            if ((done & 2047) == 0) {
                context.throwIfCancelled();
                context.report("render", double(done) / double(total));
            }
            return lessons::toneMap(display->radiosityAt(element, point, displayKey(point)), exposure);
        });
    });
    context.report("render", 1.0);
    const auto render_end = std::chrono::steady_clock::now();
    fig::writeImagePng(out, image);

    if (!options.quiet) {
        const double prepare_s = std::chrono::duration<double>(render_start - prepare_start).count();
        const double render_s = std::chrono::duration<double>(render_end - render_start).count();
        const nlohmann::json statistics = display->statistics();
        const std::uint64_t rays = total + statistics.value("rays", std::uint64_t(0));  // camera rays + the display's
        char line[512];
        std::snprintf(line, sizeof line,
                      "rendered %dx%d of %zu elements%s with %s in %.6f s: %llu rays (%.3g M rays/s; %d x %d rays per "
                      "pixel, prepare %.2f s); wrote %s",
                      width, height, mesh.size(), solved.refined ? " (the refined mesh of solution.vtp)" : "",
                      fullSpec(display_choice).c_str(), render_s, static_cast<unsigned long long>(rays),
                      double(rays) / render_s * 1e-6, settings.rays_per_axis, settings.rays_per_axis, prepare_s,
                      out.string().c_str());
        std::cerr << line << '\n';
    }
    return 0;
}

}  // namespace rad::cli
