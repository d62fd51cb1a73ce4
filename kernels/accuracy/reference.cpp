// The reference file `reference.json` (accuracy/reference.h): its JSON layout, reading and
// writing it, and the hash that ties it to one version of its scene.
//
// Layout (schema_version 2; every key required, numbers finite; a file of schema 1, written
// before faces, reads with no faces):
//   { "schema_version": 2,
//     "scene": NAME, "scene_hash": 16 HEX DIGITS, "method": TEXT,
//     "provenance": { ... how it was computed: method, estimator, seed, threads, paths, time },
//     "surfaces": [ { "name": NAME, "area": A_S, "mean": [r, g, b],
//                     "standard_error": [r, g, b], "paths": N }, ... ],     -- the scene's order
//     "faces":    [ { "name": NAME, "surface": NAME, "area": A_F, "mean": [r, g, b],
//                     "standard_error": [r, g, b], "paths": N }, ... ],     -- findFaces' order
//     "probes":   [ { "surface": NAME, "position": [x, y, z], "normal": [x, y, z],
//                     "radiosity": [r, g, b], "standard_error": [r, g, b], "paths": N }, ... ] }
// A probe names its surface, so the file reads as it stands; reading turns the name back
// into the index of that surface in "surfaces". Doubles are written in the shortest form
// that reads back to the same bits (nlohmann's dump), so write -> read is exact.
//
// Errors: every problem with a file is a UserError of one line naming the file; a problem
// with its content also names the key ("FILE: surfaces[2].mean: expected 3 finite numbers").
#include "accuracy/reference.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <system_error>

#include "core/errors.h"

namespace rad {

namespace {

constexpr int kSchemaVersion = 2;
constexpr int kSchemaBeforeFaces = 1;

nlohmann::json triple(const Vec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

// ---- reading: each helper names the key it reads in its error --------------------------

[[noreturn]] void fail(const std::string& where, const std::string& key, const std::string& what) {
    throw UserError(where + ": " + key + ": " + what);
}

const nlohmann::json& member(const nlohmann::json& object, const char* name, const std::string& where,
                             const std::string& key_path) {
    const auto it = object.find(name);
    if (it == object.end()) fail(where, key_path.empty() ? name : key_path + "." + name, "missing");
    return *it;
}

std::string keyOf(const std::string& parent, const char* name) {
    return parent.empty() ? std::string(name) : parent + "." + name;
}

double readNumber(const nlohmann::json& object, const char* name, const std::string& where, const std::string& parent) {
    const nlohmann::json& value = member(object, name, where, parent);
    if (!value.is_number() || !std::isfinite(value.get<double>()))
        fail(where, keyOf(parent, name), "expected a finite number");
    return value.get<double>();
}

long readCount(const nlohmann::json& object, const char* name, const std::string& where, const std::string& parent) {
    const nlohmann::json& value = member(object, name, where, parent);
    if (!value.is_number_integer() || value.get<long long>() < 0)
        fail(where, keyOf(parent, name), "expected a whole number >= 0");
    return long(value.get<long long>());
}

std::string readText(const nlohmann::json& object, const char* name, const std::string& where,
                     const std::string& parent) {
    const nlohmann::json& value = member(object, name, where, parent);
    if (!value.is_string()) fail(where, keyOf(parent, name), "expected a string");
    return value.get<std::string>();
}

Vec3 readTriple(const nlohmann::json& object, const char* name, const std::string& where, const std::string& parent) {
    const nlohmann::json& value = member(object, name, where, parent);
    const bool shaped = value.is_array() && value.size() == 3;
    Vec3 out(0.0);
    for (std::size_t c = 0; shaped && c < 3; ++c) {
        if (!value[c].is_number() || !std::isfinite(value[c].get<double>()))
            fail(where, keyOf(parent, name), "expected 3 finite numbers");
        out[int(c)] = value[c].get<double>();
    }
    if (!shaped) fail(where, keyOf(parent, name), "expected 3 finite numbers");
    return out;
}

const nlohmann::json& readArray(const nlohmann::json& object, const char* name, const std::string& where) {
    const nlohmann::json& value = member(object, name, where, "");
    if (!value.is_array()) fail(where, name, "expected an array");
    return value;
}

// FNV-1a 64 (Fowler, Noll, Vo): h = (h xor byte) * 1099511628211, from 14695981039346656037.
constexpr std::uint64_t kFnvOffsetBasis = 0xcbf29ce484222325ull;
constexpr std::uint64_t kFnvPrime = 0x100000001b3ull;

// Hashes the bytes of `file` into `hash`; false (hash unchanged) when it is not a readable file.
bool hashFile(const std::filesystem::path& file, std::uint64_t& hash, std::string* text = nullptr) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) return false;
    std::ifstream in(file, std::ios::binary);
    if (!in) return false;
    std::ostringstream buffer;
    buffer << in.rdbuf();
    const std::string bytes = buffer.str();
    for (unsigned char byte : bytes) hash = (hash ^ byte) * kFnvPrime;
    if (text) *text = bytes;
    return true;
}

// The file names after `mtllib` on the lines of an OBJ file.
std::vector<std::string> materialLibraries(const std::string& obj_text) {
    std::vector<std::string> names;
    std::istringstream lines(obj_text);
    std::string line;
    while (std::getline(lines, line)) {
        std::istringstream words(line);
        std::string keyword, name;
        if (!(words >> keyword) || keyword != "mtllib") continue;
        while (words >> name) names.push_back(name);
    }
    return names;
}

std::filesystem::path besideFile(const std::filesystem::path& file, const std::string& relative) {
    const std::filesystem::path name(relative);
    return name.is_absolute() ? name : file.parent_path() / name;
}

// The OBJ's own bytes and those of the MTL files it names, into `hash`.
void hashObjWithMaterials(const std::filesystem::path& obj, std::uint64_t& hash) {
    std::string text;
    if (!hashFile(obj, hash, &text)) return;
    for (const std::string& library : materialLibraries(text)) hashFile(besideFile(obj, library), hash);
}

}  // namespace

nlohmann::json Reference::toJson() const {
    nlohmann::json out = nlohmann::json::object();
    out["schema_version"] = kSchemaVersion;
    out["scene"] = scene_name;
    out["scene_hash"] = scene_hash;
    out["method"] = method;
    out["provenance"] = provenance;
    nlohmann::json surface_list = nlohmann::json::array();
    for (const ReferenceSurface& s : surfaces)
        surface_list.push_back({{"name", s.name},
                                {"area", s.area},
                                {"mean", triple(s.mean)},
                                {"standard_error", triple(s.standard_error)},
                                {"paths", s.paths}});
    out["surfaces"] = std::move(surface_list);
    nlohmann::json face_list = nlohmann::json::array();
    for (const ReferenceFace& f : faces) {
        const bool named = f.surface >= 0 && std::size_t(f.surface) < surfaces.size();
        face_list.push_back({{"name", f.name},
                             {"surface", named ? surfaces[std::size_t(f.surface)].name : std::string()},
                             {"area", f.area},
                             {"mean", triple(f.mean)},
                             {"standard_error", triple(f.standard_error)},
                             {"paths", f.paths}});
    }
    out["faces"] = std::move(face_list);
    nlohmann::json probe_list = nlohmann::json::array();
    for (const ReferenceProbe& p : probes) {
        const bool named = p.surface >= 0 && std::size_t(p.surface) < surfaces.size();
        probe_list.push_back({{"surface", named ? surfaces[std::size_t(p.surface)].name : std::string()},
                              {"position", triple(p.position)},
                              {"normal", triple(p.normal)},
                              {"radiosity", triple(p.radiosity)},
                              {"standard_error", triple(p.standard_error)},
                              {"paths", p.paths}});
    }
    out["probes"] = std::move(probe_list);
    return out;
}

Reference Reference::fromJson(const nlohmann::json& json, const std::string& where) {
    if (!json.is_object()) throw UserError(where + ": expected a JSON object");
    const nlohmann::json& version = member(json, "schema_version", where, "");
    if (!version.is_number_integer() ||
        (version.get<long long>() != kSchemaVersion && version.get<long long>() != kSchemaBeforeFaces))
        fail(where, "schema_version",
             "expected " + std::to_string(kSchemaVersion) + " (or " + std::to_string(kSchemaBeforeFaces) + ")");
    const bool has_faces = version.get<long long>() >= kSchemaVersion;

    Reference out;
    out.scene_name = readText(json, "scene", where, "");
    out.scene_hash = readText(json, "scene_hash", where, "");
    out.method = readText(json, "method", where, "");
    out.provenance = member(json, "provenance", where, "");
    if (!out.provenance.is_object()) fail(where, "provenance", "expected an object");

    std::map<std::string, int> surface_index;
    const nlohmann::json& surface_list = readArray(json, "surfaces", where);
    for (std::size_t k = 0; k < surface_list.size(); ++k) {
        const std::string key = "surfaces[" + std::to_string(k) + "]";
        const nlohmann::json& entry = surface_list[k];
        if (!entry.is_object()) fail(where, key, "expected an object");
        ReferenceSurface s;
        s.name = readText(entry, "name", where, key);
        s.area = readNumber(entry, "area", where, key);
        s.mean = readTriple(entry, "mean", where, key);
        s.standard_error = readTriple(entry, "standard_error", where, key);
        s.paths = readCount(entry, "paths", where, key);
        if (!surface_index.emplace(s.name, int(k)).second)
            fail(where, key + ".name", "surface \"" + s.name + "\" appears twice");
        out.surfaces.push_back(std::move(s));
    }

    // The index of the surface an entry's "surface" names.
    auto surfaceNamed = [&](const nlohmann::json& entry, const std::string& key) {
        const std::string surface = readText(entry, "surface", where, key);
        const auto found = surface_index.find(surface);
        if (found == surface_index.end()) fail(where, key + ".surface", "no surface named \"" + surface + "\"");
        return found->second;
    };
    if (has_faces) {
        const nlohmann::json& face_list = readArray(json, "faces", where);
        for (std::size_t k = 0; k < face_list.size(); ++k) {
            const std::string key = "faces[" + std::to_string(k) + "]";
            const nlohmann::json& entry = face_list[k];
            if (!entry.is_object()) fail(where, key, "expected an object");
            ReferenceFace f;
            f.name = readText(entry, "name", where, key);
            f.surface = surfaceNamed(entry, key);
            f.area = readNumber(entry, "area", where, key);
            f.mean = readTriple(entry, "mean", where, key);
            f.standard_error = readTriple(entry, "standard_error", where, key);
            f.paths = readCount(entry, "paths", where, key);
            out.faces.push_back(std::move(f));
        }
    }

    const nlohmann::json& probe_list = readArray(json, "probes", where);
    for (std::size_t k = 0; k < probe_list.size(); ++k) {
        const std::string key = "probes[" + std::to_string(k) + "]";
        const nlohmann::json& entry = probe_list[k];
        if (!entry.is_object()) fail(where, key, "expected an object");
        ReferenceProbe p;
        p.surface = surfaceNamed(entry, key);
        p.position = readTriple(entry, "position", where, key);
        p.normal = readTriple(entry, "normal", where, key);
        p.radiosity = readTriple(entry, "radiosity", where, key);
        p.standard_error = readTriple(entry, "standard_error", where, key);
        p.paths = readCount(entry, "paths", where, key);
        out.probes.push_back(p);
    }
    return out;
}

Reference readReference(const std::filesystem::path& file) {
    const std::string where = file.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) throw UserError(where + ": cannot open file");
    std::ifstream in(file, std::ios::binary);
    if (!in) throw UserError(where + ": cannot open file");
    nlohmann::json json;
    try {
        json = nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
        // e.what() is "[json.exception.parse_error.101] parse error at line L, column C: ...".
        std::string text = e.what();
        if (const auto close = text.find("] "); close != std::string::npos) text = text.substr(close + 2);
        throw UserError(where + ": not valid JSON: " + text);
    }
    return Reference::fromJson(json, where);
}

void writeReference(const std::filesystem::path& file, const Reference& reference) {
    const std::string text = reference.toJson().dump(2) + "\n";
    std::filesystem::path partial = file;
    partial += ".partial";
    {
        std::ofstream out(partial, std::ios::binary | std::ios::trunc);
        if (!out) throw UserError(file.string() + ": cannot write (cannot create " + partial.string() + ")");
        out << text;
        out.flush();
        if (!out) {
            out.close();
            std::error_code ignored;
            std::filesystem::remove(partial, ignored);
            throw UserError(file.string() + ": write failed (disk full?)");
        }
    }
    std::error_code ec;
    std::filesystem::rename(partial, file, ec);  // complete files only: the rename is atomic
    if (ec) {
        std::error_code ignored;
        std::filesystem::remove(partial, ignored);
        throw UserError(file.string() + ": cannot write: " + ec.message());
    }
}

std::string hashScene(const Scene& scene) {
    std::uint64_t hash = kFnvOffsetBasis;
    const std::filesystem::path scene_file(scene.path);
    std::string text;
    if (hashFile(scene_file, hash, &text)) {
        if (scene_file.extension() == ".json") {
            // A JSON scene may take its geometry and materials from an OBJ file.
            const nlohmann::json json = nlohmann::json::parse(text, nullptr, false);
            if (json.is_object() && json.contains("obj") && json["obj"].is_string())
                hashObjWithMaterials(besideFile(scene_file, json["obj"].get<std::string>()), hash);
        } else if (scene_file.extension() == ".obj") {
            for (const std::string& library : materialLibraries(text)) hashFile(besideFile(scene_file, library), hash);
        }
    }
    char digits[17];
    std::snprintf(digits, sizeof digits, "%016llx", static_cast<unsigned long long>(hash));
    return digits;
}

bool isReferenceFile(const std::filesystem::path& file) {
    const std::string name = file.filename().string();
    const std::string suffix = ".reference.json";
    return name == "reference.json" ||
           (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0);
}

std::filesystem::path defaultReferencePath(const Scene& scene) {
    // scenes/NAME/NAME.json -> scenes/NAME/reference.json; any other scene (several in a folder,
    // as in scenes/hard/) -> STEM.reference.json beside it. An existing STEM.reference.json wins.
    const std::filesystem::path file(scene.path);
    const std::filesystem::path own = file.parent_path() / (file.stem().string() + ".reference.json");
    if (std::filesystem::exists(own)) return own;
    const std::filesystem::path folder = file.parent_path();
    const std::string folder_name = std::filesystem::absolute(file).parent_path().filename().string();
    return folder_name == file.stem().string() ? folder / "reference.json" : own;
}

}  // namespace rad
