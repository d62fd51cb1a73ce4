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

double parseNumber(const std::map<std::string, std::string>& row, const char* column, const fs::path& file) {
    const auto it = row.find(column);
    char* end = nullptr;
    const double v = it == row.end() ? 0.0 : std::strtod(it->second.c_str(), &end);
    if (it == row.end() || it->second.empty() || end != it->second.c_str() + it->second.size())
        throw UserError(file.string() + ": row " + (row.count("id") ? row.at("id") : std::string("?")) +
                        " has no number in column " + column);
    return v;
}

// run.json's scene file and mesher spec.
struct SolveRecord {
    std::string scene, mesher;
    std::size_t refinements = 0;  // meshes the solve refined (run.json's "refinements")
};

SolveRecord readRunJson(const fs::path& folder) {
    const fs::path file = folder / "run.json";
    std::ifstream in(file);
    if (!in) throw UserError(folder.string() + ": not a `radiosity solve` output folder (no run.json)");
    nlohmann::json run;
    try {
        in >> run;
        SolveRecord record{run.at("scene").at("path").get<std::string>(),
                           run.at("kernels").at("mesher").at("spec").get<std::string>()};
        if (run.contains("refinements") && run["refinements"].is_array()) record.refinements = run["refinements"].size();
        return record;
    } catch (const nlohmann::json::exception&) {
        throw UserError(file.string() + ": not the run.json of `radiosity solve` (needs scene.path and "
                                        "kernels.mesher.spec)");
    }
}

// B per element from elements.csv, checked against the rebuilt mesh (count and centroids), so
// that a scene file changed since the solve is an error rather than a wrong picture.
std::vector<Rgb> readSolution(const fs::path& folder, const Mesh& mesh) {
    const fs::path file = folder / "elements.csv";
    if (!fs::exists(file)) throw UserError(folder.string() + ": not a `radiosity solve` output folder (no elements.csv)");
    const auto rows = readCsvRows(file);
    if (rows.size() != mesh.size())
        throw UserError(file.string() + ": " + std::to_string(rows.size()) + " elements, but the scene meshed as in "
                        "run.json has " + std::to_string(mesh.size()) + " (was the scene file changed since the solve?)");
    double diameter = 0.0;
    for (const Vec3& p : mesh.points) diameter = std::max(diameter, glm::length(p - mesh.points.front()));
    std::vector<Rgb> radiosity(mesh.size());
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const auto& row = rows[i];
        const Vec3 centroid(parseNumber(row, "cx", file), parseNumber(row, "cy", file), parseNumber(row, "cz", file));
        if (glm::length(centroid - mesh.elements[i].centroid) > 1e-9 * std::max(diameter, 1e-300))
            throw UserError(file.string() + ": element " + std::to_string(i) + " is not where the scene, meshed as in "
                            "run.json, puts it (was the scene file changed since the solve?)");
        radiosity[i] = Rgb(parseNumber(row, "radiosity_r", file), parseNumber(row, "radiosity_g", file),
                           parseNumber(row, "radiosity_b", file));
    }
    return radiosity;
}

// The numbers of one ascii DataArray of a .vtp file: the one named `name`, or (empty name) the
// first one after `section` (the unnamed <Points> array).
std::vector<double> vtpArray(const std::string& text, const std::string& section, const std::string& name,
                             const fs::path& file) {
    std::size_t at = section.empty() ? 0 : text.find("<" + section);
    if (at != std::string::npos) at = name.empty() ? text.find("<DataArray", at) : text.find("Name=\"" + name + "\"", at);
    const std::size_t open = at == std::string::npos ? at : text.find('>', at);
    const std::size_t close = open == std::string::npos ? open : text.find("</DataArray>", open);
    if (close == std::string::npos)
        throw UserError(file.string() + ": no " + (name.empty() ? section : name) + " array (not a solution.vtp of `radiosity solve`)");
    std::vector<double> out;
    std::stringstream in(text.substr(open + 1, close - open - 1));
    std::string field;
    while (in >> field) {
        char* end = nullptr;
        const double v = std::strtod(field.c_str(), &end);
        if (end != field.c_str() + field.size())
            throw UserError(file.string() + ": '" + field + "' in the " + (name.empty() ? section : name) + " array is not a number");
        out.push_back(v);
    }
    return out;
}

// The final mesh of a solve that refined it, read back: points and polygons from
// OUT_DIR/solution.vtp (kernels/io/output.cpp writeVtp), each element's surface, area, centroid,
// normal, reflectance and emission from elements.csv (the solve's own numbers, not recomputed).
// T-vertices (a point inside another element's edge on the same surface) are anchored to the
// longest such edge, as the adaptive mesher anchors them, so that Gouraud display has no crack.
Mesh readFinalMesh(const fs::path& folder, const Mesh& first) {
    const fs::path vtp = folder / "solution.vtp", csv = folder / "elements.csv";
    std::ifstream in(vtp);
    if (!in) throw UserError(folder.string() + ": the solve refined its mesh and its solution.vtp, which holds the final mesh, is missing");
    std::stringstream buffer;
    buffer << in.rdbuf();
    const std::string text = buffer.str();
    const std::vector<double> xyz = vtpArray(text, "Points", "", vtp);
    const std::vector<double> connectivity = vtpArray(text, "Polys", "connectivity", vtp);
    const std::vector<double> offsets = vtpArray(text, "Polys", "offsets", vtp);
    const std::vector<double> surfaces = vtpArray(text, "CellData", "surface", vtp);
    if (xyz.size() % 3 != 0) throw UserError(vtp.string() + ": the Points array does not hold x y z triples");
    if (!fs::exists(csv)) throw UserError(folder.string() + ": not a `radiosity solve` output folder (no elements.csv)");
    const auto rows = readCsvRows(csv);
    if (rows.size() != offsets.size() || surfaces.size() != offsets.size())
        throw UserError(csv.string() + ": " + std::to_string(rows.size()) + " elements, but " + vtp.string() + " has " +
                        std::to_string(offsets.size()) + " polygons (are they of the same solve?)");
    Mesh mesh;
    mesh.surfaces = first.surfaces;
    mesh.polygons = first.polygons;
    for (std::size_t k = 0; k < xyz.size(); k += 3) mesh.points.emplace_back(xyz[k], xyz[k + 1], xyz[k + 2]);
    std::size_t begin = 0;
    for (std::size_t i = 0; i < offsets.size(); ++i) {
        const auto& row = rows[i];
        const std::size_t end = std::size_t(offsets[i]);
        if (end < begin + 3 || end > connectivity.size())
            throw UserError(vtp.string() + ": polygon " + std::to_string(i) + " has bad offsets");
        Element e;
        for (std::size_t k = begin; k < end; ++k) {
            const double v = connectivity[k];
            if (!(v >= 0) || v >= double(mesh.points.size()))
                throw UserError(vtp.string() + ": polygon " + std::to_string(i) + " names a point that does not exist");
            e.vertex_ids.push_back(int(v));
        }
        begin = end;
        const double surface = surfaces[i];
        const auto name = row.find("surface");
        if (!(surface >= 0) || surface >= double(mesh.surfaces.size()) || name == row.end() ||
            name->second != mesh.surfaces[std::size_t(surface)].name)
            throw UserError(csv.string() + ": element " + std::to_string(i) + " is not on the surface that " + vtp.string() +
                            " and the scene name (was the scene file changed since the solve?)");
        e.surface = int(surface);
        e.area = parseNumber(row, "area", csv);
        e.centroid = Vec3(parseNumber(row, "cx", csv), parseNumber(row, "cy", csv), parseNumber(row, "cz", csv));
        e.normal = Vec3(parseNumber(row, "nx", csv), parseNumber(row, "ny", csv), parseNumber(row, "nz", csv));
        e.reflectance = Rgb(parseNumber(row, "rho_r", csv), parseNumber(row, "rho_g", csv), parseNumber(row, "rho_b", csv));
        e.emission = Rgb(parseNumber(row, "emission_r", csv), parseNumber(row, "emission_g", csv),
                         parseNumber(row, "emission_b", csv));
        mesh.elements.push_back(std::move(e));
    }
    // T-vertices: per surface, a point strictly inside an element edge (a, b) it is not a corner
    // of, at (1 - t) a + t b; the longest such edge, applied longest first.
    double diameter = 0.0;
    for (const Vec3& p : mesh.points) diameter = std::max(diameter, glm::length(p - mesh.points.front()));
    const double tolerance = 1e-9 * std::max(diameter, 1e-300);
    std::vector<std::vector<int>> points_of(mesh.surfaces.size());
    {
        std::vector<std::vector<char>> seen(mesh.surfaces.size());
        for (const Element& e : mesh.elements) {
            auto& mark = seen[std::size_t(e.surface)];
            mark.resize(mesh.points.size(), 0);
            for (int v : e.vertex_ids)
                if (!mark[std::size_t(v)]) mark[std::size_t(v)] = 1, points_of[std::size_t(e.surface)].push_back(v);
        }
    }
    std::vector<std::pair<double, Anchor>> found(mesh.points.size(), {0.0, Anchor{-1, 0, 0, 0.0}});
    for (const Element& e : mesh.elements) {
        const std::size_t m = e.vertex_ids.size();
        for (std::size_t k = 0; k < m; ++k) {
            const int a = e.vertex_ids[k], b = e.vertex_ids[(k + 1) % m];
            const Vec3 pa = mesh.points[std::size_t(a)], ab = mesh.points[std::size_t(b)] - pa;
            const double length = glm::length(ab);
            if (!(length > tolerance)) continue;
            for (int p : points_of[std::size_t(e.surface)]) {
                if (p == a || p == b) continue;
                const Vec3 ap = mesh.points[std::size_t(p)] - pa;
                const double t = glm::dot(ap, ab) / (length * length);
                if (t * length <= tolerance || (1.0 - t) * length <= tolerance) continue;
                if (glm::length(ap - t * ab) > tolerance) continue;  // not on the edge's line
                if (length > found[std::size_t(p)].first) found[std::size_t(p)] = {length, Anchor{p, a, b, t}};
            }
        }
    }
    std::vector<std::pair<double, Anchor>> anchors;
    for (const auto& f : found)
        if (f.second.point >= 0) anchors.push_back(f);
    std::stable_sort(anchors.begin(), anchors.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
    for (const auto& f : anchors) mesh.anchors.push_back(f.second);
    return mesh;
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

// A key for a point's random numbers: its coordinates' bits hashed. The renderer hits the
// same point for the same sub-pixel on any thread, so the key (and the value) is the same.
std::uint64_t pointKey(const Vec3& p) {
    std::uint64_t key = 0;
    for (int c = 0; c < 3; ++c) {
        std::uint64_t bits;
        std::memcpy(&bits, &p[c], sizeof bits);
        key = splitmix64(key ^ bits);
    }
    return key;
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

    const SolveRecord record = readRunJson(folder);
    if (!fs::exists(record.scene))
        throw UserError((folder / "run.json").string() + ": the scene " + record.scene +
                        " is not found (run render from the folder the solve ran in)");
    auto scene = std::make_shared<Scene>(loadScene(record.scene));

    ProgressLine progress(options.quiet);
    RunContext context;
    context.cancel = interruptToken();
    context.seed = options.seed;
    context.threads = options.threads;
    context.progress = [&](const std::string& stage, double fraction) { progress(stage, fraction); };
    context.warn = [&](const std::string& message) {
        if (!options.quiet) std::cerr << "warning: " << message << '\n';
    };
    DriverOptions driver_options;
    driver_options.seed = options.seed;
    driver_options.threads = options.threads;
    Driver driver(scene, driver_options, context);
    driver.setMesher(chooseKernel<Mesher>(record.mesher, (folder / "run.json").string() + ": kernels.mesher"));
    driver.checkPredictedSize(false);
    // A first mesh is rebuilt (the mesher is deterministic) and checked against elements.csv; a
    // mesh the solve refined is read back from solution.vtp.
    std::optional<Mesh> final_mesh;
    if (record.refinements > 0) final_mesh = readFinalMesh(folder, driver.mesh());
    const Mesh& mesh = final_mesh ? *final_mesh : driver.mesh();
    const std::vector<Rgb> radiosity = readSolution(folder, mesh);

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
            return lessons::toneMap(display->radiosityAt(element, point, pointKey(point)), exposure);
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
                      width, height, mesh.size(), final_mesh ? " (the refined mesh of solution.vtp)" : "",
                      fullSpec(display_choice).c_str(), render_s, static_cast<unsigned long long>(rays),
                      double(rays) / render_s * 1e-6, settings.rays_per_axis, settings.rays_per_axis, prepare_s,
                      out.string().c_str());
        std::cerr << line << '\n';
    }
    return 0;
}

}  // namespace rad::cli
