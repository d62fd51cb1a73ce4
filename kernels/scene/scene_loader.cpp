// loadScene: picks the reader by file extension, and the polygon clean-up that both the
// OBJ and the JSON reader share (duplicate vertices, degeneracy, non-planar and
// non-convex polygons). See scene_loader.h for the rules.
#include "scene/scene_loader.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/errors.h"
#include "core/geometry.h"

namespace rad {
namespace scene_detail {

std::string printable(const std::string& text) {
    static const char* hex = "0123456789abcdef";
    std::string out;
    for (const char c : text) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '\n') out += "\\n";
        else if (c == '\r') out += "\\r";
        else if (c == '\t') out += "\\t";
        else if (u < 0x20 || u == 0x7f) out += std::string("\\x") + hex[u >> 4] + hex[u & 15];
        else out += c;
    }
    return out;
}

void fail(const SourceLocation& where, const std::string& what) {
    // One line whatever the input held: file names, keys and values quoted from the
    // input may contain newlines or other control characters.
    throw UserError(printable(where.str() + ": " + what));
}

bool isReadableFile(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return false;
    std::ifstream probe(path, std::ios::binary);
    return bool(probe);
}

std::string readTextFile(const std::string& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        fail({path, 0}, "cannot open file: it is a directory");
    // Devices, FIFOs and sockets could block or never end (/dev/zero, /dev/stdin).
    if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
        fail({path, 0}, "cannot open file: it is not a regular file");
    std::ifstream in(path, std::ios::binary);
    if (!in) fail({path, 0}, std::string("cannot open file (") + std::strerror(errno) + ")");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) fail({path, 0}, "cannot read file");
    return text.str();
}

std::string directoryOf(const std::string& path) {
    return std::filesystem::path(path).parent_path().string();
}

std::string joinPath(const std::string& folder, const std::string& relative) {
    const std::filesystem::path rel(relative);
    if (rel.is_absolute() || folder.empty()) return rel.string();
    return (std::filesystem::path(folder) / rel).lexically_normal().string();
}

std::string fileStem(const std::string& path) {
    return std::filesystem::path(path).stem().string();
}

namespace {

std::string formatNumber(double value) {
    std::ostringstream out;
    out.precision(3);
    out << value;
    return out.str();
}

}  // namespace

void addInputPolygon(Scene& scene, std::vector<Vec3> vertices, int surface,
                     const SourceLocation& where, std::vector<glm::dvec2> texcoords) {
    for (const Vec3& v : vertices)
        if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
            fail(where, "face has a non-finite vertex coordinate");
    const bool textured = !texcoords.empty() && texcoords.size() == vertices.size();

    // Repeated consecutive vertices (within a tiny fraction of the polygon's size).
    const std::size_t given = vertices.size();
    const double tolerance = 1e-12 * polygonDiameter(vertices);
    std::vector<Vec3> polygon;
    std::vector<glm::dvec2> uv;  // the kept vertices' texture coordinates
    for (std::size_t k = 0; k < vertices.size(); ++k)
        if (polygon.empty() || glm::length(vertices[k] - polygon.back()) > tolerance) {
            polygon.push_back(vertices[k]);
            if (textured) uv.push_back(texcoords[k]);
        }
    while (polygon.size() > 1 && glm::length(polygon.back() - polygon.front()) <= tolerance) {
        polygon.pop_back();
        if (textured) uv.pop_back();
    }
    if (polygon.size() < 3)
        fail(where, "face has fewer than 3 distinct vertices (" + std::to_string(polygon.size()) +
                        " distinct of " + std::to_string(given) + ")");

    const double diameter = polygonDiameter(polygon);
    const double tiny_area = 1e-12 * diameter * diameter;
    if (!(polygonArea(polygon) > tiny_area))
        fail(where, "face has zero area (its vertices are collinear)");

    auto emit = [&](std::vector<Vec3> vs, std::vector<glm::dvec2> ts) {
        InputPolygon p;
        p.vertices = std::move(vs);
        p.texcoords = std::move(ts);
        p.surface = surface;
        p.where = where;
        scene.polygons.push_back(std::move(p));
    };

    const double off_plane = nonPlanarity(polygon);
    const bool planar = off_plane <= 1e-5;
    if (planar && isConvex(polygon)) {
        emit(std::move(polygon), std::move(uv));
        return;
    }
    std::size_t kept = 0;
    for (const auto& t : triangulate(polygon)) {
        std::vector<Vec3> triangle{polygon[t[0]], polygon[t[1]], polygon[t[2]]};
        if (!(polygonArea(triangle) > tiny_area)) continue;  // sliver of collinear vertices
        emit(std::move(triangle), textured ? std::vector<glm::dvec2>{uv[t[0]], uv[t[1]], uv[t[2]]}
                                           : std::vector<glm::dvec2>{});
        ++kept;
    }
    if (!planar)
        scene.warnings.push_back(where.str() + ": face is not planar (a vertex is " +
                                 formatNumber(off_plane) +
                                 " of its diameter off its plane); split into " +
                                 std::to_string(kept) + " triangles");
}

}  // namespace scene_detail

double metresPerUnit(const std::string& units) {
    if (units == "m") return 1.0;
    if (units == "cm") return 0.01;
    if (units == "mm") return 0.001;
    if (units == "in") return 0.0254;  // exactly, by definition
    if (units == "ft") return 0.3048;
    return 0.0;
}

Scene loadScene(const std::string& path) {
    using namespace scene_detail;
    std::string ext = std::filesystem::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    Scene scene;
    if (ext == ".obj") {
        scene = loadObjScene(path);
    } else if (ext == ".json") {
        scene = loadJsonScene(path);
    } else {
        readTextFile(path);  // a missing file is reported as such first
        fail({path, 0}, "unknown scene file type '" + ext + "' (expected .obj or .json)");
    }
    if (scene.polygons.empty()) fail({path, 0}, "the scene has no polygons");
    // A scanned model exports thousands of slightly non-planar quads: the first few are named,
    // the rest counted in one line (Lucy's box had 16,000 such warnings, in run.json too).
    constexpr std::size_t kNamedNonPlanar = 10;
    std::vector<std::string> warnings;
    std::size_t non_planar = 0;
    for (std::string& w : scene.warnings) {
        const bool is_non_planar = w.find(": face is not planar (") != std::string::npos;
        non_planar += is_non_planar;
        if (!is_non_planar || non_planar <= kNamedNonPlanar) warnings.push_back(std::move(w));
    }
    if (non_planar > kNamedNonPlanar)
        warnings.push_back(path + ": " + std::to_string(non_planar - kNamedNonPlanar) + " more faces are not planar (" +
                           std::to_string(non_planar) + " in all), each split into triangles");
    scene.warnings = std::move(warnings);
    scene.name = fileStem(path);
    scene.path = path;
    return scene;
}

}  // namespace rad
