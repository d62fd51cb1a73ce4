#include "cli/solve_folder.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "core/driver.h"
#include "core/random.h"
#include "io/output.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;

namespace rad::cli {

namespace {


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
    const char* p = text.c_str() + open + 1;
    const char* const stop = text.c_str() + close;
    while (true) {
        while (p < stop && std::isspace(static_cast<unsigned char>(*p))) ++p;
        if (p >= stop) break;
        char* end = nullptr;
        const double v = std::strtod(p, &end);
        if (end == p || end > stop || (end < stop && !std::isspace(static_cast<unsigned char>(*end)))) {
            const char* word_end = p;
            while (word_end < stop && !std::isspace(static_cast<unsigned char>(*word_end))) ++word_end;
            throw UserError(file.string() + ": '" + std::string(p, word_end) + "' in the " + (name.empty() ? section : name) +
                            " array is not a number");
        }
        out.push_back(v);
        p = end;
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

}  // namespace

std::string readWholeFile(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw UserError(file.string() + ": cannot be read");
    std::stringstream buffer;
    buffer << in.rdbuf();
    return buffer.str();
}

SolveFolder loadSolveFolder(const fs::path& folder, const RunContext& context, std::uint64_t seed, int threads) {
    if (!fs::is_directory(folder)) throw UserError(folder.string() + ": no such folder");
    const SolveRecord record = readRunJson(folder);
    if (!fs::exists(record.scene))
        throw UserError((folder / "run.json").string() + ": the scene " + record.scene +
                        " is not found (run the command from the folder the solve ran in)");
    SolveFolder out;
    out.folder = folder;
    {
        std::ifstream in(folder / "run.json");
        in >> out.run;  // parsed once already by readRunJson
    }
    auto scene = std::make_shared<Scene>(loadScene(record.scene));
    out.scene = scene;
    DriverOptions driver_options;
    driver_options.seed = seed;
    driver_options.threads = threads;
    Driver driver(scene, driver_options, context);
    driver.setMesher(chooseKernel<Mesher>(record.mesher, (folder / "run.json").string() + ": kernels.mesher"));
    driver.checkPredictedSize(false);
    // A first mesh is rebuilt (the mesher is deterministic) and checked against elements.csv; a
    // mesh the solve refined is read back from solution.vtp.
    out.refined = record.refinements > 0;
    out.mesh = out.refined ? readFinalMesh(folder, driver.mesh()) : driver.mesh();
    out.radiosity = readSolution(folder, out.mesh);
    return out;
}

std::uint64_t displayKey(const Vec3& point) {
    std::uint64_t key = 0;
    for (int c = 0; c < 3; ++c) {
        std::uint64_t bits;
        std::memcpy(&bits, &point[c], sizeof bits);
        key = splitmix64(key ^ bits);
    }
    return key;
}

std::vector<SnapshotFile> listSnapshots(const fs::path& folder) {
    std::vector<SnapshotFile> out;
    const fs::path dir = folder / "snapshots";
    if (!fs::is_directory(dir)) return out;
    for (const auto& entry : fs::directory_iterator(dir)) {
        const std::string name = entry.path().filename().string();
        const std::string prefix = "iteration_", suffix = ".vtp";
        if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
            name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
            continue;
        const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
        if (!std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); })) continue;
        out.push_back({std::stol(digits), entry.path()});
    }
    std::sort(out.begin(), out.end(), [](const SnapshotFile& a, const SnapshotFile& b) { return a.iteration < b.iteration; });
    return out;
}

std::vector<Rgb> readSnapshotRadiosity(const SnapshotFile& snapshot, const Mesh& mesh) {
    const std::string text = readWholeFile(snapshot.file);
    const std::vector<double> offsets = vtpArray(text, "Polys", "offsets", snapshot.file);
    if (offsets.size() != mesh.size())
        throw UserError(snapshot.file.string() + ": " + std::to_string(offsets.size()) + " polygons, but the final mesh has " +
                        std::to_string(mesh.size()) + " (a refining mesher's earlier mesh: only snapshots of the final "
                        "mesh can be exported)");
    const std::vector<double> values = vtpArray(text, "CellData", "radiosity", snapshot.file);
    if (values.size() != 3 * mesh.size())
        throw UserError(snapshot.file.string() + ": the radiosity array has " + std::to_string(values.size()) +
                        " numbers, expected 3 per polygon (" + std::to_string(3 * mesh.size()) + ")");
    std::vector<Rgb> out(mesh.size());
    for (std::size_t i = 0; i < mesh.size(); ++i) out[i] = Rgb(values[3 * i], values[3 * i + 1], values[3 * i + 2]);
    return out;
}

}  // namespace rad::cli
