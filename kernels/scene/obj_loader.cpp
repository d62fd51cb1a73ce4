// Wavefront OBJ + MTL reading. tinyobjloader parses the files (faces, materials, which
// material each face uses); a small line scanner of our own reads the same lines again to
// know each face's line number, the group/object it is in, and the positions, Kd and Ke
// in double precision (the packaged tinyobjloader stores float), and to check everything
// with file:line messages before tinyobjloader sees it. The two are cross-checked face by
// face. Naming and material rules: see scene_loader.h.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <utility>

#include <glm/gtc/constants.hpp>
#include <tiny_obj_loader.h>

#include "core/errors.h"
#include "scene/scene_loader.h"
#include "scene/texture.h"

namespace rad::scene_detail {
namespace {

// One line of text split into whitespace-separated tokens.
struct Line {
    int number = 0;
    std::string text;
    std::vector<std::string> tokens;
};

// Splits at "\n", "\r\n" and a lone "\r", as tinyobjloader does. With `continuations`
// (OBJ files), a line ending in a backslash goes on in the next one: the two are one line,
// the backslash read as a space, numbered as the first.
std::vector<Line> splitLines(const std::string& text, bool continuations = false) {
    std::vector<Line> lines;
    std::string current;
    int number = 1, first = 1;  // the physical line, and the one the logical line began on
    auto finish = [&] {
        if (continuations) {
            std::size_t end = current.find_last_not_of(" \t");
            if (end != std::string::npos && current[end] == '\\') {
                current.resize(end);
                current += ' ';
                ++number;
                return;  // the line goes on
            }
        }
        Line line;
        line.number = first;
        first = ++number;
        line.text = current;
        std::size_t i = 0;
        while (i < current.size()) {
            while (i < current.size() && (current[i] == ' ' || current[i] == '\t')) ++i;
            std::size_t j = i;
            while (j < current.size() && current[j] != ' ' && current[j] != '\t') ++j;
            if (j > i) line.tokens.push_back(current.substr(i, j - i));
            i = j;
        }
        lines.push_back(std::move(line));
        current.clear();
    };
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (c == '\n') {
            finish();
        } else if (c == '\r') {
            if (i + 1 < text.size() && text[i + 1] == '\n') ++i;
            finish();
        } else {
            current += c;
        }
    }
    if (!current.empty()) finish();
    if (!current.empty()) {  // a backslash on the last line: nothing follows it
        current.pop_back();
        continuations = false;
        finish();
    }
    return lines;
}

// OBJ and MTL are text: a control character other than tab (a NUL byte, say) means the
// file is binary or corrupt, and its lines cannot be trusted.
void checkText(const Line& line, const std::string& path) {
    for (std::size_t i = 0; i < line.text.size(); ++i) {
        const auto c = static_cast<unsigned char>(line.text[i]);
        if ((c < 0x20 && c != '\t') || c == 0x7f) {
            static const char* hex = "0123456789abcdef";
            fail({path, line.number}, std::string("not a text file: byte 0x") + hex[c >> 4] + hex[c & 15] +
                                          " in column " + std::to_string(i + 1));
        }
    }
}

bool parseDouble(const std::string& token, double& value) {
    const char* begin = token.c_str();
    char* end = nullptr;
    value = std::strtod(begin, &end);
    return end != begin && *end == '\0';
}

bool parseInt(const std::string& token, long& value) {
    const char* begin = token.c_str();
    char* end = nullptr;
    value = std::strtol(begin, &end, 10);
    return end != begin && *end == '\0';
}

std::string joinTokens(const std::vector<std::string>& tokens, std::size_t from) {
    std::string out;
    for (std::size_t i = from; i < tokens.size(); ++i) out += (out.empty() ? "" : " ") + tokens[i];
    return out;
}

// Reads "KEY r g b" (exactly three finite numbers) from an MTL line.
Rgb readRgb(const Line& line, const SourceLocation& where) {
    const std::string& key = line.tokens[0];
    if (line.tokens.size() != 4)
        fail(where, key + " needs three numbers r g b (got " +
                        std::to_string(line.tokens.size() - 1) + " values)");
    Rgb c;
    for (int i = 0; i < 3; ++i) {
        if (!parseDouble(line.tokens[1 + i], c[i]))
            fail(where, key + ": '" + line.tokens[1 + i] + "' is not a number");
        if (!std::isfinite(c[i])) fail(where, key + ": non-finite value '" + line.tokens[1 + i] + "'");
    }
    return c;
}

const char* channelName(int i) { return i == 0 ? "red" : i == 1 ? "green" : "blue"; }

struct Material {
    SourceLocation defined;  // the newmtl line
    bool has_kd = false;
    Rgb kd{0.5};
    Rgb ke{0.0};
    // What radiosity cannot simulate, as written ("Ks 0.5 0.5 0.5"), for the warning.
    std::vector<std::string> ignored;
    bool specular = false;   // a Ks with a channel above zero
    std::string texture;     // map_Kd, resolved against the MTL file's folder; "" for none
    SourceLocation texture_line;
};

// The numbers on an MTL line, as many as parse (for the statements only reported).
std::vector<double> numbersOf(const Line& line) {
    std::vector<double> out;
    for (std::size_t i = 1; i < line.tokens.size(); ++i) {
        double v = 0.0;
        if (!parseDouble(line.tokens[i], v)) break;
        out.push_back(v);
    }
    return out;
}

// What an MTL statement that radiosity cannot simulate changes, if anything: a specular
// colour above zero (Ks, and then its exponent Ns), transparency (d < 1, Tr > 0, and then
// the refractive index Ni), or an illumination model beyond diffuse + highlight (illum >= 3:
// mirror, glass, ray-traced). Values that change nothing (Ks 0 0 0, d 1, illum 2) are not
// reported. Ns and Ni are judged at the end of the material (they depend on the others).
struct Reported {
    std::vector<double> ks, ns, ni, d, tr, illum;
    std::string ks_text, ns_text, ni_text, d_text, tr_text, illum_text;
};

void finishReported(const Reported& r, Material& m) {
    auto positive = [](const std::vector<double>& v) {
        return std::any_of(v.begin(), v.end(), [](double x) { return x > 0.0; });
    };
    m.specular = positive(r.ks);
    const bool transparent = (!r.d.empty() && r.d[0] < 1.0) || (!r.tr.empty() && r.tr[0] > 0.0);
    if (m.specular) m.ignored.push_back(r.ks_text + " (specular colour)");
    if (m.specular && !r.ns_text.empty()) m.ignored.push_back(r.ns_text + " (specular exponent)");
    if (!r.d.empty() && r.d[0] < 1.0) m.ignored.push_back(r.d_text + " (transparency)");
    if (!r.tr.empty() && r.tr[0] > 0.0) m.ignored.push_back(r.tr_text + " (transparency)");
    if (transparent && !r.ni_text.empty()) m.ignored.push_back(r.ni_text + " (refractive index)");
    if (!r.illum.empty() && r.illum[0] >= 3.0) m.ignored.push_back(r.illum_text + " (reflection/refraction model)");
}

// The file of "map_Kd [-options] FILE": options (a word starting with '-' and the numbers
// or on/off words after it) are skipped and reported; the rest, with its spaces, is the file.
std::string textureFile(const Line& line, std::string& options) {
    std::size_t i = 1;
    while (i < line.tokens.size() && line.tokens[i].size() > 1 && line.tokens[i][0] == '-') {
        options += (options.empty() ? "" : " ") + line.tokens[i++];
        double v = 0.0;
        while (i + 1 < line.tokens.size() &&
               (parseDouble(line.tokens[i], v) || line.tokens[i] == "on" || line.tokens[i] == "off"))
            options += " " + line.tokens[i++];
    }
    return joinTokens(line.tokens, i);
}

// Scans one MTL file: checks newmtl/Kd/Ke lines and records their values (first
// definition of a name wins, as in tinyobjloader).
void scanMtl(const std::string& path, std::map<std::string, Material>& materials) {
    const std::string text = readTextFile(path);
    std::string current;  // name of the material being read; "" before the first newmtl
    std::map<std::string, Material> local;
    std::vector<std::string> order;
    std::map<std::string, Reported> reported;
    for (const Line& line : splitLines(text)) {
        checkText(line, path);
        if (line.tokens.empty() || line.tokens[0][0] == '#') continue;
        const SourceLocation where{path, line.number};
        const std::string& key = line.tokens[0];
        if (key == "newmtl") {
            if (line.tokens.size() != 2)
                fail(where, "newmtl needs one material name (one word)");
            // tinyobjloader takes the rest of the line verbatim as the name.
            const std::size_t at = line.text.find("newmtl") + 7;
            if (line.text.substr(at) != line.tokens[1])
                fail(where, "newmtl '" + line.tokens[1] +
                                "': write the name after a single space, with nothing after it");
            current = line.tokens[1];
            if (!local.count(current)) {
                local[current].defined = where;
                order.push_back(current);
            }
        } else if (key == "Kd" || key == "Ke") {
            if (current.empty()) fail(where, key + " before any newmtl");
            const Rgb value = readRgb(line, where);
            Material& m = local[current];
            for (int i = 0; i < 3; ++i) {
                if (key == "Kd" && (value[i] < 0.0 || value[i] > 1.0))
                    fail(where, "Kd " + std::string(channelName(i)) + " reflectance " +
                                    line.tokens[1 + i] + " of material '" + current +
                                    "' is outside [0, 1]");
                if (key == "Ke" && value[i] < 0.0)
                    fail(where, "Ke " + std::string(channelName(i)) + " radiance " +
                                    line.tokens[1 + i] + " of material '" + current +
                                    "' is negative");
            }
            if (key == "Kd") {
                m.kd = value;
                m.has_kd = true;
            } else {
                m.ke = value;
            }
        } else if (key == "Ks" || key == "Ns" || key == "Ni" || key == "d" || key == "Tr" || key == "illum") {
            if (current.empty()) continue;  // nothing to report it for
            Reported& r = reported[current];
            const std::string text = joinTokens(line.tokens, 0);
            const std::vector<double> numbers = numbersOf(line);
            if (key == "Ks") r.ks = numbers, r.ks_text = text;
            else if (key == "Ns") r.ns = numbers, r.ns_text = text;
            else if (key == "Ni") r.ni = numbers, r.ni_text = text;
            else if (key == "d") r.d = numbers, r.d_text = text;
            else if (key == "Tr") r.tr = numbers, r.tr_text = text;
            else r.illum = numbers, r.illum_text = text;
        } else if (key == "map_Kd") {
            if (current.empty()) fail(where, "map_Kd before any newmtl");
            std::string options;
            const std::string file = textureFile(line, options);
            if (file.empty()) fail(where, "map_Kd needs a file name");
            Material& m = local[current];
            m.texture = joinPath(directoryOf(path), file);
            m.texture_line = where;
            if (!options.empty()) m.ignored.push_back("map_Kd options " + options);
        }
    }
    for (const std::string& name : order) {
        finishReported(reported[name], local[name]);
        materials.emplace(name, local[name]);
    }
}

struct ScannedFace {
    int line = 0;
    std::vector<int> vertices;  // 0-based
    int last_texcoord = -1, last_normal = -1;  // the largest vt / vn index used (0-based), -1: none
    std::vector<int> texcoords;  // per corner, 0-based; empty unless every corner has one
    std::string surface;        // group, else object, else "default"
    std::string material;       // "" when no usemtl came before
};

struct ObjScan {
    std::vector<Vec3> positions;
    std::vector<glm::dvec2> texcoords;  // vt u v (v defaults to 0)
    std::vector<ScannedFace> faces;
    std::map<std::string, Material> materials;
    std::vector<std::string> material_files;
    int ignored_elements = 0, first_ignored_line = 0;
    int coloured_vertices = 0, first_coloured_line = 0;
    // The file as tinyobjloader gets it: one statement a line (continuations joined), tokens
    // one space apart, each material library on a line of its own, named by its index.
    std::string normalised;
};

// Resolves one index of a face corner ("3", "-1"); `count` is how many were defined so far.
int resolveIndex(const std::string& token, const std::string& part, int count,
                 const SourceLocation& where, const char* what) {
    long index = 0;
    if (!parseInt(part, index) || index == 0)
        fail(where, "bad vertex reference '" + token + "' (" + what +
                        " index must be a non-zero integer)");
    if (index < 0) {
        if (count + index < 0)
            fail(where, "vertex reference '" + token + "' points before the first " + what);
        return int(count + index);
    }
    return int(index - 1);
}

ObjScan scanObj(const std::string& path) {
    const std::string text = readTextFile(path);
    ObjScan scan;
    std::string group, object, material;
    int texcoords = 0, normals = 0;
    for (const Line& line : splitLines(text, /*continuations=*/true)) {
        checkText(line, path);
        if (line.tokens.empty() || line.tokens[0][0] == '#') continue;
        const SourceLocation where{path, line.number};
        const std::string& key = line.tokens[0];
        const std::size_t values = line.tokens.size() - 1;
        if (key == "v") {
            if (values != 3 && values != 4 && values != 6)
                fail(where, "vertex needs 3 coordinates x y z (got " + std::to_string(values) +
                                " values)");
            Vec3 p;
            for (std::size_t i = 0; i < values; ++i) {
                double value = 0.0;
                if (!parseDouble(line.tokens[1 + i], value))
                    fail(where, "vertex coordinate '" + line.tokens[1 + i] + "' is not a number");
                if (!std::isfinite(value))
                    fail(where, "vertex coordinate '" + line.tokens[1 + i] + "' is not finite");
                if (i < 3) p[int(i)] = value;
            }
            scan.positions.push_back(p);
            if (values == 6 && scan.coloured_vertices++ == 0) scan.first_coloured_line = line.number;  // v x y z r g b
        } else if (key == "vt") {
            ++texcoords;
            glm::dvec2 uv{0.0};
            for (std::size_t i = 0; i < std::min<std::size_t>(values, 2); ++i)
                if (!parseDouble(line.tokens[1 + i], uv[int(i)]) || !std::isfinite(uv[int(i)]))
                    fail(where, "texture coordinate '" + line.tokens[1 + i] + "' is not a finite number");
            if (values == 0) fail(where, "vt needs a texture coordinate u [v [w]]");
            scan.texcoords.push_back(uv);
        } else if (key == "vn") {
            ++normals;
        } else if (key == "f") {
            if (values < 3)
                fail(where, "face has " + std::to_string(values) +
                                " vertex references; a face needs at least 3");
            if (values > 255)
                fail(where, "face has " + std::to_string(values) +
                                " vertices; at most 255 are supported");
            ScannedFace face;
            face.line = line.number;
            face.surface = !group.empty() ? group : !object.empty() ? object : "default";
            face.material = material;
            for (std::size_t i = 1; i < line.tokens.size(); ++i) {
                const std::string& token = line.tokens[i];
                std::vector<std::string> parts{""};
                for (char c : token) {
                    if (c == '/') parts.emplace_back();
                    else parts.back() += c;
                }
                if (parts.size() > 3)
                    fail(where, "bad vertex reference '" + token + "' (expected v, v/vt, "
                                "v//vn or v/vt/vn)");
                face.vertices.push_back(
                    resolveIndex(token, parts[0], int(scan.positions.size()), where, "vertex"));
                // Texture coordinates and normals are not used, but a reference to one that
                // does not exist is a broken file all the same (checked at the end, like v).
                if (parts.size() > 1 && !parts[1].empty()) {
                    const int t = resolveIndex(token, parts[1], texcoords, where, "texture coordinate");
                    face.last_texcoord = std::max(face.last_texcoord, t);
                    face.texcoords.push_back(t);
                }
                if (parts.size() > 2 && !parts[2].empty())
                    face.last_normal =
                        std::max(face.last_normal, resolveIndex(token, parts[2], normals, where, "normal"));
            }
            if (face.texcoords.size() != face.vertices.size()) face.texcoords.clear();
            scan.faces.push_back(std::move(face));
        } else if (key == "g") {
            group = joinTokens(line.tokens, 1);
        } else if (key == "o") {
            object = joinTokens(line.tokens, 1);
            group.clear();
        } else if (key == "usemtl") {
            if (values != 1) fail(where, "usemtl needs one material name (one word)");
            material = line.tokens[1];
            if (!scan.materials.count(material)) {
                std::string libraries;
                for (const std::string& f : scan.material_files)
                    libraries += (libraries.empty() ? "" : ", ") + f;
                fail(where, "usemtl '" + material + "': no such material" +
                                (libraries.empty() ? std::string(" (no mtllib before it)")
                                                   : " in " + libraries));
            }
        } else if (key == "mtllib") {
            if (values == 0) fail(where, "mtllib needs a file name");
            // Every file listed is read (a name with spaces: the whole rest of the line, when
            // that is a file); several mtllib lines add up; a file read before is not read again.
            const std::string whole = line.text.substr(line.text.find("mtllib") + 7);
            std::vector<std::string> names(line.tokens.begin() + 1, line.tokens.end());
            const std::string trimmed = whole.substr(0, whole.find_last_not_of(" \t") + 1);
            if (values > 1 && isReadableFile(joinPath(directoryOf(path), trimmed.substr(trimmed.find_first_not_of(" \t")))))
                names = {trimmed.substr(trimmed.find_first_not_of(" \t"))};
            for (const std::string& name : names) {
                const std::string file = joinPath(directoryOf(path), name);
                if (!isReadableFile(file))  // also refuses folders and devices
                    fail(where, "cannot open material library '" + name + "' (looked in '" +
                                    (directoryOf(path).empty() ? std::string(".") : directoryOf(path)) + "')");
                auto known = std::find(scan.material_files.begin(), scan.material_files.end(), file);
                if (known == scan.material_files.end()) {
                    scanMtl(file, scan.materials);
                    scan.material_files.push_back(file);
                    known = scan.material_files.end() - 1;
                }
                // tinyobjloader reads one library per line, by our number for it.
                scan.normalised += "mtllib " + std::to_string(known - scan.material_files.begin()) + "\n";
            }
            continue;
        } else if (key == "l" || key == "p") {
            if (scan.ignored_elements++ == 0) scan.first_ignored_line = line.number;
        }
        // Other statements (s, vp, curves, ...) do not matter for radiosity.
        scan.normalised += joinTokens(line.tokens, 0) + "\n";
    }
    for (const ScannedFace& face : scan.faces) {
        for (int v : face.vertices)
            if (v >= int(scan.positions.size()))
                fail({path, face.line}, "face refers to vertex " + std::to_string(v + 1) +
                                            ", but the file has only " +
                                            std::to_string(scan.positions.size()) + " vertices");
        if (face.last_texcoord >= texcoords)
            fail({path, face.line}, "face refers to texture coordinate " + std::to_string(face.last_texcoord + 1) +
                                        ", but the file has only " + std::to_string(texcoords) + " (vt lines)");
        if (face.last_normal >= normals)
            fail({path, face.line}, "face refers to normal " + std::to_string(face.last_normal + 1) +
                                        ", but the file has only " + std::to_string(normals) + " (vn lines)");
    }
    return scan;
}

// tinyobjloader's material libraries, by the index the line scan gave them ("mtllib 0").
class LibraryReader final : public tinyobj::MaterialReader {
public:
    explicit LibraryReader(const std::vector<std::string>& files) : files_(files) {}
    bool operator()(const std::string& id, std::vector<tinyobj::material_t>* materials,
                    std::map<std::string, int>* names, std::string* warn, std::string* err) override {
        const std::size_t index = std::size_t(std::stoul(id));
        std::ifstream in(files_.at(index), std::ios::binary);
        if (!in) return false;
        tinyobj::LoadMtl(names, materials, &in, warn, err);
        return true;
    }

private:
    const std::vector<std::string>& files_;
};

// The warnings a material gets, once: no Kd; what radiosity ignores of it; black because
// all it reflects is specular.
void describeMaterial(const std::string& name, const Material& m, std::vector<std::string>& warnings) {
    if (!m.has_kd) warnings.push_back(m.defined.str() + ": material '" + name + "' has no Kd; using 0.5 grey");
    if (!m.ignored.empty()) {
        std::string list;
        for (const std::string& item : m.ignored) list += (list.empty() ? "" : ", ") + item;
        warnings.push_back(m.defined.str() + ": material '" + name +
                           "': radiosity simulates diffuse reflection only; ignored: " + list);
    }
    if (m.has_kd && m.kd == Rgb(0.0) && m.specular)
        warnings.push_back(m.defined.str() + ": material '" + name +
                           "' has Kd 0 0 0 and reflects only specularly (Ks): it will be black");
}

std::string firstLine(const std::string& text) {
    const std::size_t end = text.find('\n');
    return end == std::string::npos ? text : text.substr(0, end);
}

}  // namespace

Scene loadObjScene(const std::string& path, ObjMaterials* materials, bool textures) {
    const ObjScan scan = scanObj(path);

    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> tiny_materials;
    std::string warn, err;
    std::istringstream normalised(scan.normalised);
    LibraryReader libraries(scan.material_files);
    if (!tinyobj::LoadObj(&attrib, &shapes, &tiny_materials, &warn, &err, &normalised, &libraries,
                          /*triangulate=*/false))
        fail({path, 0}, "tinyobjloader: " + firstLine(err));

    // tinyobjloader's faces in file order, with the name of their material.
    struct TinyFace {
        std::vector<int> vertices;
        std::string material;
    };
    std::vector<TinyFace> tiny_faces;
    for (const tinyobj::shape_t& shape : shapes) {
        std::size_t offset = 0;
        for (std::size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
            TinyFace face;
            const std::size_t n = shape.mesh.num_face_vertices[f];
            for (std::size_t k = 0; k < n; ++k)
                face.vertices.push_back(shape.mesh.indices[offset + k].vertex_index);
            offset += n;
            const int id = f < shape.mesh.material_ids.size() ? shape.mesh.material_ids[f] : -1;
            if (id >= 0 && id < int(tiny_materials.size())) face.material = tiny_materials[id].name;
            tiny_faces.push_back(std::move(face));
        }
    }
    if (tiny_faces.size() != scan.faces.size() ||
        attrib.vertices.size() != 3 * scan.positions.size())
        fail({path, 0}, "tinyobjloader read " + std::to_string(tiny_faces.size()) +
                            " faces, the line scan " + std::to_string(scan.faces.size()) +
                            "; cannot match faces to lines");

    Scene scene;
    std::map<std::pair<std::string, std::string>, int> surface_ids;  // (name, material)
    std::set<std::string> names_used;
    int faces_without_material = 0, first_without_material = 0;
    int faces_without_texcoords = 0, first_without_texcoords = 0;
    std::set<std::string> described;  // materials already warned about
    // Each texture file read once; one that cannot be read leaves Kd alone, with a warning.
    std::map<std::string, std::shared_ptr<const Texture>> read_textures;
    auto texture = [&](const Material& m) -> std::shared_ptr<const Texture> {
        auto at = read_textures.find(m.texture);
        if (at != read_textures.end()) return at->second;
        std::shared_ptr<const Texture> t;
        try {
            t = readTexture(m.texture);
        } catch (const UserError& e) {
            scene.warnings.push_back(m.texture_line.str() + ": map_Kd: " + e.what() + "; using Kd alone");
        }
        return read_textures[m.texture] = t;
    };
    for (std::size_t i = 0; i < scan.faces.size(); ++i) {
        const ScannedFace& face = scan.faces[i];
        const SourceLocation where{path, face.line};
        if (tiny_faces[i].vertices != face.vertices || tiny_faces[i].material != face.material)
            fail(where, "tinyobjloader read this face differently from the line scan");

        const auto key = std::make_pair(face.surface, face.material);
        auto found = surface_ids.find(key);
        if (found == surface_ids.end()) {
            Surface surface;
            surface.name = face.surface;
            if (names_used.count(face.surface))
                surface.name += "/" + (face.material.empty() ? std::string("default") : face.material);
            names_used.insert(face.surface);
            if (face.material.empty()) {
                surface.reflectance = Rgb(0.5);
            } else {
                const Material& m = scan.materials.at(face.material);
                surface.reflectance = m.kd;
                surface.emitted_radiosity = glm::pi<double>() * m.ke;
                if (textures && !m.texture.empty()) surface.texture = texture(m);
                if (described.insert(face.material).second) describeMaterial(face.material, m, scene.warnings);
            }
            found = surface_ids.emplace(key, int(scene.surfaces.size())).first;
            scene.surfaces.push_back(surface);
            if (materials) materials->of_surface.push_back(face.material);
        }
        if (face.material.empty() && faces_without_material++ == 0)
            first_without_material = face.line;

        std::vector<Vec3> vertices;
        for (int v : face.vertices) vertices.push_back(scan.positions[v]);
        std::vector<glm::dvec2> uv;  // only where a texture will use them
        if (scene.surfaces[std::size_t(found->second)].texture) {
            for (int t : face.texcoords) uv.push_back(scan.texcoords[std::size_t(t)]);
            if (uv.empty() && faces_without_texcoords++ == 0) first_without_texcoords = face.line;
        }
        addInputPolygon(scene, std::move(vertices), found->second, where, std::move(uv));
    }
    if (faces_without_texcoords > 0)
        scene.warnings.push_back(SourceLocation{path, first_without_texcoords}.str() + ": " +
                                 std::to_string(faces_without_texcoords) +
                                 " textured face(s) have no texture coordinates (v/vt); they get Kd alone");
    if (faces_without_material > 0)
        scene.warnings.push_back(
            SourceLocation{path, first_without_material}.str() + ": " +
            std::to_string(faces_without_material) +
            " face(s) have no material (no usemtl before them); they get Kd 0.5 grey and "
            "no emission");
    if (scan.coloured_vertices > 0)
        scene.warnings.push_back(SourceLocation{path, scan.first_coloured_line}.str() + ": " +
                                 std::to_string(scan.coloured_vertices) +
                                 " vertex colour(s) (v x y z r g b) ignored; materials give the colour");
    if (scan.ignored_elements > 0)
        scene.warnings.push_back(SourceLocation{path, scan.first_ignored_line}.str() + ": " +
                                 std::to_string(scan.ignored_elements) +
                                 " line/point element(s) (l, p) ignored");
    if (materials)
        for (const auto& entry : scan.materials) materials->defined.push_back(entry.first);
    scene.name = fileStem(path);
    scene.path = path;
    return scene;
}

}  // namespace rad::scene_detail
