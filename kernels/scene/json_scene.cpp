// JSON scene files (schema: see scene_loader.h and scenes/README.md). nlohmann-json parses
// the text through a SAX handler of ours that builds the document and remembers the line
// of every value and key (nlohmann 3.11 keeps no positions), so that each error can name
// its line: an iterator that counts the bytes the parser has read gives the position at
// each SAX event.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>

#include <glm/gtc/constants.hpp>
#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "scene/scene_loader.h"

namespace rad::scene_detail {
namespace {

using Json = nlohmann::ordered_json;

// A char iterator that publishes how far the parser has read.
class CountingIterator {
public:
    using iterator_category = std::input_iterator_tag;
    using value_type = char;
    using difference_type = std::ptrdiff_t;
    using pointer = const char*;
    using reference = const char&;

    CountingIterator(const char* at, const char** furthest) : at_(at), furthest_(furthest) {}
    reference operator*() const { return *at_; }
    CountingIterator& operator++() {
        ++at_;
        if (at_ > *furthest_) *furthest_ = at_;
        return *this;
    }
    CountingIterator operator++(int) {
        CountingIterator old = *this;
        ++*this;
        return old;
    }
    bool operator==(const CountingIterator& other) const { return at_ == other.at_; }
    bool operator!=(const CountingIterator& other) const { return at_ != other.at_; }

private:
    const char* at_;
    const char** furthest_;
};

std::string escapeKey(const std::string& key) {  // as in a JSON pointer
    std::string out;
    for (char c : key) {
        if (c == '~') out += "~0";
        else if (c == '/') out += "~1";
        else out += c;
    }
    return out;
}
std::string child(const std::string& pointer, const std::string& key) {
    return pointer + "/" + escapeKey(key);
}
std::string child(const std::string& pointer, std::size_t index) {
    return pointer + "/" + std::to_string(index);
}

// Builds the document and a map from JSON pointer to line (for members: the key's line).
class LineRecordingSax {
public:
    LineRecordingSax(const std::string& text, const char** furthest)
        : text_(text), furthest_(furthest) {}

    Json root;
    std::map<std::string, int> lines;
    std::string error;  // set when parsing stopped
    int error_line = 0;

    bool null() { return place(Json(nullptr)); }
    bool boolean(bool b) { return place(Json(b)); }
    bool number_integer(Json::number_integer_t v) { return place(Json(v)); }
    bool number_unsigned(Json::number_unsigned_t v) { return place(Json(v)); }
    bool number_float(Json::number_float_t v, const Json::string_t&) { return place(Json(v)); }
    bool string(Json::string_t& s) { return place(Json(s)); }
    bool binary(Json::binary_t& b) { return place(Json(b)); }
    bool start_object(std::size_t) { return open(Json::object()); }
    bool start_array(std::size_t) { return open(Json::array()); }
    bool end_object() { return close(); }
    bool end_array() { return close(); }

    bool key(Json::string_t& k) {
        const int line = currentLine();
        if (stack_.back()->contains(k)) {
            error = "duplicate key \"" + k + "\"";
            error_line = line;
            return false;
        }
        key_ = k;
        lines[child(pointers_.back(), k)] = line;
        return true;
    }

    bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& ex) {
        error_line = lineOf(position == 0 ? 0 : position - 1);
        // "[json.exception.parse_error.101] parse error at line 3, column 5: REASON", or
        // "[json.exception.out_of_range.406] number overflow parsing '1e999'"
        std::string what = ex.what();
        if (!what.empty() && what[0] == '[' && what.find("] ") != std::string::npos)
            what = what.substr(what.find("] ") + 2);
        if (dynamic_cast<const nlohmann::detail::parse_error*>(&ex) != nullptr) {
            const std::size_t at = what.find(": ");
            if (what.rfind("parse error", 0) == 0 && at != std::string::npos)
                what = what.substr(at + 2);
            error = "JSON syntax error: " + what;
        } else {
            error = "bad JSON value: " + what;
        }
        return false;
    }

private:
    // The line of the character at byte `offset` (1-based), counting newlines so far.
    int lineOf(std::size_t offset) {
        offset = std::min(offset, text_.size());
        if (offset < counted_to_) {  // not expected (positions only grow), but be exact
            counted_to_ = 0;
            line_ = 1;
        }
        for (; counted_to_ < offset; ++counted_to_)
            if (text_[counted_to_] == '\n') ++line_;
        return line_;
    }
    // The line of the last character the parser read: the end of the current token (or,
    // after a number, the character just after it, which is still on the number's line
    // since a newline is counted as the end of the line it ends).
    int currentLine() {
        const std::size_t read = std::size_t(*furthest_ - text_.data());
        return lineOf(read == 0 ? 0 : read - 1);
    }

    Json* insert(Json&& value, std::string& pointer) {
        if (stack_.empty()) {
            root = std::move(value);
            pointer = "";
            lines[pointer] = currentLine();
            return &root;
        }
        Json* parent = stack_.back();
        if (parent->is_array()) {
            pointer = child(pointers_.back(), parent->size());
            lines[pointer] = currentLine();
            parent->push_back(std::move(value));
            return &parent->back();
        }
        pointer = child(pointers_.back(), key_);  // its line is the key's
        (*parent)[key_] = std::move(value);
        return &(*parent)[key_];
    }
    bool place(Json&& value) {
        std::string pointer;
        insert(std::move(value), pointer);
        return true;
    }
    bool open(Json&& container) {
        std::string pointer;
        Json* at = insert(std::move(container), pointer);
        stack_.push_back(at);
        pointers_.push_back(pointer);
        return true;
    }
    bool close() {
        stack_.pop_back();
        pointers_.pop_back();
        return true;
    }

    const std::string& text_;
    const char** furthest_;
    std::vector<Json*> stack_;
    std::vector<std::string> pointers_;
    std::string key_;
    std::size_t counted_to_ = 0;
    int line_ = 1;
};

// Checks values of the parsed document, reporting errors at their lines.
class Checker {
public:
    Checker(std::string file, const std::map<std::string, int>& lines)
        : file_(std::move(file)), lines_(lines) {}

    const std::string& file() const { return file_; }

    SourceLocation at(std::string pointer) const {
        for (;;) {
            auto found = lines_.find(pointer);
            if (found != lines_.end()) return {file_, found->second};
            if (pointer.empty()) return {file_, 0};
            pointer = pointer.substr(0, pointer.rfind('/'));
        }
    }
    [[noreturn]] void error(const std::string& pointer, const std::string& what) const {
        fail(at(pointer), what);
    }

    static std::string typeName(const Json& j) {
        if (j.is_null()) return "null";
        if (j.is_boolean()) return "a boolean";
        if (j.is_number()) return "a number";
        if (j.is_string()) return "a string";
        if (j.is_array()) return "an array";
        if (j.is_object()) return "an object";
        return "binary data";
    }

    void keys(const Json& j, const std::string& pointer, const std::string& what,
              const std::vector<std::string>& valid) const {
        for (const auto& item : j.items()) {
            bool ok = false;
            for (const std::string& v : valid) ok = ok || item.key() == v;
            if (ok) continue;
            std::string list;
            for (const std::string& v : valid) list += (list.empty() ? "" : ", ") + v;
            error(child(pointer, item.key()),
                  "unknown key \"" + item.key() + "\" in " + what + "; valid keys: " + list);
        }
    }
    void object(const Json& j, const std::string& pointer, const std::string& what) const {
        if (!j.is_object()) error(pointer, what + " must be an object {...}, not " + typeName(j));
    }
    void array(const Json& j, const std::string& pointer, const std::string& what) const {
        if (!j.is_array()) error(pointer, what + " must be an array [...], not " + typeName(j));
    }
    std::string string(const Json& j, const std::string& pointer, const std::string& what) const {
        if (!j.is_string()) error(pointer, what + " must be a string, not " + typeName(j));
        return j.get<std::string>();
    }
    double number(const Json& j, const std::string& pointer, const std::string& what) const {
        if (!j.is_number()) error(pointer, what + " must be a number, not " + typeName(j));
        const double v = j.get<double>();
        if (!std::isfinite(v)) error(pointer, what + " is not a finite number");
        return v;
    }
    Vec3 vec3(const Json& j, const std::string& pointer, const std::string& what) const {
        if (!j.is_array() || j.size() != 3)
            error(pointer, what + " must be an array of three numbers [x, y, z], not " +
                               (j.is_array() ? "an array of " + std::to_string(j.size())
                                             : typeName(j)));
        Vec3 v;
        for (int i = 0; i < 3; ++i) v[i] = number(j[i], child(pointer, std::size_t(i)), what);
        return v;
    }
    // A number (grey) or [r, g, b].
    Rgb rgb(const Json& j, const std::string& pointer, const std::string& what) const {
        if (j.is_number()) return Rgb(number(j, pointer, what));
        if (!j.is_array() || j.size() != 3)
            error(pointer, what + " must be a number or an array of three numbers [r, g, b]");
        Rgb c;
        for (int i = 0; i < 3; ++i) c[i] = number(j[i], child(pointer, std::size_t(i)), what);
        return c;
    }

private:
    std::string file_;
    const std::map<std::string, int>& lines_;
};

const char* channelName(int i) { return i == 0 ? "red" : i == 1 ? "green" : "blue"; }

std::string formatValue(double v) { return Json(v).dump(); }

// A word usable in "NAME:key=value": non-empty, no spaces or , = :
bool isWord(const std::string& s) {
    if (s.empty()) return false;
    for (char c : s)
        if (c == ',' || c == '=' || c == ':' || std::isspace(static_cast<unsigned char>(c)) ||
            std::iscntrl(static_cast<unsigned char>(c)))
            return false;
    return true;
}

std::string kernelSpec(const Checker& check, const Json& j, const std::string& pointer,
                       const std::string& what) {
    if (j.is_string()) {
        const std::string spec = j.get<std::string>();
        const std::size_t colon = spec.find(':');
        bool ok = isWord(spec.substr(0, colon));
        if (ok && colon != std::string::npos) {
            const std::string rest = spec.substr(colon + 1);
            std::size_t start = 0;
            for (;;) {
                const std::size_t comma = rest.find(',', start);
                const std::string pair = rest.substr(start, comma == std::string::npos
                                                                ? std::string::npos
                                                                : comma - start);
                const std::size_t eq = pair.find('=');
                ok = ok && eq != std::string::npos && isWord(pair.substr(0, eq)) &&
                     isWord(pair.substr(eq + 1));
                if (comma == std::string::npos) break;
                start = comma + 1;
            }
        }
        if (!ok)
            check.error(pointer, what + " \"" + spec +
                                     "\" is not of the form NAME or NAME:key=value,key=value");
        return spec;
    }
    if (!j.is_object())
        check.error(pointer, what + " must be a string \"NAME:key=value,...\" or an object "
                                    "{\"kernel\": NAME, key: value, ...}, not " +
                                 Checker::typeName(j));
    if (!j.contains("kernel"))
        check.error(pointer, what + " needs \"kernel\": the kernel's name");
    const std::string kernel = check.string(j["kernel"], child(pointer, "kernel"), what + ".kernel");
    if (!isWord(kernel))
        check.error(child(pointer, "kernel"), what + ".kernel \"" + kernel +
                                                  "\" must be one word without , = :");
    std::string spec = kernel;
    bool first = true;
    for (const auto& item : j.items()) {
        if (item.key() == "kernel") continue;
        const std::string at = child(pointer, item.key());
        if (!isWord(item.key()))
            check.error(at, what + " key \"" + item.key() + "\" must be one word without , = :");
        const Json& v = item.value();
        std::string text;
        if (v.is_boolean()) {
            text = v.get<bool>() ? "true" : "false";
        } else if (v.is_number()) {
            check.number(v, at, what + "." + item.key());
            text = v.dump();
        } else if (v.is_string() && isWord(v.get<std::string>())) {
            text = v.get<std::string>();
        } else {
            check.error(at, what + "." + item.key() +
                                " must be a number, a boolean or one word without , = : (not " +
                                (v.is_string() ? "\"" + v.get<std::string>() + "\"" : Checker::typeName(v)) +
                                ")");
        }
        spec += (first ? ":" : ",") + item.key() + "=" + text;
        first = false;
    }
    return spec;
}

Camera readCamera(const Checker& check, const Json& j, const std::string& pointer) {
    check.object(j, pointer, "camera");
    check.keys(j, pointer, "camera", {"position", "look_at", "up", "vertical_fov_degrees"});
    for (const char* required : {"position", "look_at"})
        if (!j.contains(required))
            check.error(pointer, std::string("camera needs \"") + required + "\": [x, y, z]");
    Camera camera;
    camera.position = check.vec3(j["position"], child(pointer, "position"), "camera.position");
    camera.look_at = check.vec3(j["look_at"], child(pointer, "look_at"), "camera.look_at");
    if (j.contains("up")) camera.up = check.vec3(j["up"], child(pointer, "up"), "camera.up");
    if (j.contains("vertical_fov_degrees")) {
        const std::string at = child(pointer, "vertical_fov_degrees");
        camera.vertical_fov_degrees = check.number(j["vertical_fov_degrees"], at,
                                                   "camera.vertical_fov_degrees");
        if (!(camera.vertical_fov_degrees > 0.0 && camera.vertical_fov_degrees < 180.0))
            check.error(at, "camera.vertical_fov_degrees must be between 0 and 180 (exclusive)");
    }
    const Vec3 view = camera.look_at - camera.position;
    if (glm::length(view) == 0.0)
        check.error(child(pointer, "look_at"), "camera.look_at is the camera position");
    if (glm::length(glm::cross(view, camera.up)) <= 1e-12 * glm::length(view) * glm::length(camera.up))
        check.error(j.contains("up") ? child(pointer, "up") : pointer,
                    "camera.up must not be zero or parallel to the viewing direction");
    return camera;
}

// "reflectance": a number (grey) or [r, g, b], each channel in [0, 1].
Rgb readReflectance(const Checker& check, const Json& j, const std::string& pointer, const std::string& label) {
    const Rgb rho = check.rgb(j, pointer, label + " reflectance");
    for (int i = 0; i < 3; ++i)
        if (!(rho[i] >= 0.0 && rho[i] <= 1.0))
            check.error(pointer, label + ": " + channelName(i) + " reflectance " + formatValue(rho[i]) +
                                     " is outside [0, 1]");
    return rho;
}

// One of "emitted_radiance" (L_e) and "emitted_radiosity" (B_e = pi L_e) in object `j` at
// `pointer`, as B_e; nothing when neither is given.
std::optional<Rgb> readEmission(const Checker& check, const Json& j, const std::string& pointer,
                                const std::string& label) {
    const bool radiance = j.contains("emitted_radiance");
    const bool radiosity = j.contains("emitted_radiosity");
    if (radiance && radiosity) {
        // Name the line of whichever of the two comes second.
        const std::string a = child(pointer, "emitted_radiance"), b = child(pointer, "emitted_radiosity");
        const SourceLocation la = check.at(a), lb = check.at(b);
        check.error(la.line > lb.line ? a : b,
                    label + ": give emitted_radiance (L_e) or emitted_radiosity "
                            "(B_e = pi L_e), not both");
    }
    if (!radiance && !radiosity) return std::nullopt;
    const char* key = radiance ? "emitted_radiance" : "emitted_radiosity";
    const std::string ep = child(pointer, key);
    const Rgb e = check.rgb(j[key], ep, label + " " + key);
    for (int i = 0; i < 3; ++i)
        if (e[i] < 0.0)
            check.error(ep, label + ": " + channelName(i) + " " + key + " " + formatValue(e[i]) + " is negative");
    return radiance ? glm::pi<double>() * e : e;  // B_e = pi L_e for a diffuse emitter
}

// Inline surfaces, appended to those already in `scene` (an OBJ file's, when both are
// given); names must be unique among all of them.
void readSurfaces(const Checker& check, const Json& j, const std::string& pointer, Scene& scene) {
    check.array(j, pointer, "surfaces");
    if (j.empty()) check.error(pointer, "surfaces is empty");
    std::set<std::string> names;
    for (const Surface& s : scene.surfaces) names.insert(s.name);
    const std::set<std::string> obj_names = names;
    for (std::size_t s = 0; s < j.size(); ++s) {
        const Json& js = j[s];
        const std::string sp = child(pointer, s);
        const std::string what = "surfaces[" + std::to_string(s) + "]";
        check.object(js, sp, what);
        check.keys(js, sp, "a surface",
                   {"name", "reflectance", "emitted_radiance", "emitted_radiosity", "polygons"});
        for (const char* required : {"name", "reflectance", "polygons"})
            if (!js.contains(required))
                check.error(sp, what + " needs \"" + required + "\"");
        Surface surface;
        surface.name = check.string(js["name"], child(sp, "name"), what + ".name");
        if (surface.name.empty()) check.error(child(sp, "name"), what + ".name is empty");
        if (!names.insert(surface.name).second)
            check.error(child(sp, "name"), "surface name \"" + surface.name + "\" is used twice" +
                                               (obj_names.count(surface.name) ? " (the OBJ file has a surface of that name)"
                                                                              : ""));
        const std::string label = "surface \"" + surface.name + "\"";
        surface.reflectance = readReflectance(check, js["reflectance"], child(sp, "reflectance"), label);
        if (const auto e = readEmission(check, js, sp, label)) surface.emitted_radiosity = *e;

        const int id = int(scene.surfaces.size());
        scene.surfaces.push_back(surface);

        const std::string pp = child(sp, "polygons");
        const Json& polygons = js["polygons"];
        check.array(polygons, pp, label + " polygons");
        if (polygons.empty()) check.error(pp, label + " has no polygons");
        for (std::size_t p = 0; p < polygons.size(); ++p) {
            const std::string ppp = child(pp, p);
            const Json& jp = polygons[p];
            const std::string pwhat = label + " polygon " + std::to_string(p);
            if (!jp.is_array() || (!jp.empty() && !jp[0].is_array()))
                check.error(ppp, pwhat + " must be an array of vertices [[x, y, z], ...]");
            std::vector<Vec3> vertices;
            for (std::size_t v = 0; v < jp.size(); ++v)
                vertices.push_back(check.vec3(jp[v], child(ppp, v), pwhat + " vertex"));
            addInputPolygon(scene, std::move(vertices), id, check.at(ppp));
        }
    }
}

// "materials": {"NAME": {"reflectance": ..., "emitted_radiance" | "emitted_radiosity": ...}}:
// overrides of the OBJ file's materials by their MTL name; every surface made with that
// material takes the values given (the others keep the MTL's).
void readMaterials(const Checker& check, const Json& j, const std::string& pointer, const ObjMaterials& obj,
                   Scene& scene) {
    check.object(j, pointer, "materials");
    for (const auto& item : j.items()) {
        const std::string& name = item.key();
        const std::string mp = child(pointer, name);
        if (std::find(obj.defined.begin(), obj.defined.end(), name) == obj.defined.end()) {
            std::string list;
            for (const std::string& m : obj.defined) list += (list.empty() ? "" : ", ") + m;
            check.error(mp, "materials: the OBJ file has no material \"" + name + "\"; its materials: " +
                                (list.empty() ? "none" : list));
        }
        const Json& jm = item.value();
        const std::string label = "material \"" + name + "\"";
        check.object(jm, mp, label);
        check.keys(jm, mp, "a material", {"reflectance", "emitted_radiance", "emitted_radiosity"});
        if (jm.empty())
            check.error(mp, label + " changes nothing: give reflectance, emitted_radiance or emitted_radiosity");
        std::optional<Rgb> reflectance;
        if (jm.contains("reflectance"))
            reflectance = readReflectance(check, jm["reflectance"], child(mp, "reflectance"), label);
        const std::optional<Rgb> emission = readEmission(check, jm, mp, label);
        for (std::size_t k = 0; k < scene.surfaces.size() && k < obj.of_surface.size(); ++k) {
            if (obj.of_surface[k] != name) continue;
            if (reflectance) scene.surfaces[k].reflectance = *reflectance;
            if (emission) scene.surfaces[k].emitted_radiosity = *emission;
        }
    }
}

// "expected": {"radiosity": {"floor": 1.09, "wall": [r, g, b]},
//              "form_factors": [{"from": "a", "to": "b", "value": 0.2}],
//              "relative_tolerance": 1e-6}
void readExpected(const Checker& check, const Json& j, const std::string& pointer, Scene& scene) {
    check.object(j, pointer, "expected");
    check.keys(j, pointer, "expected", {"radiosity", "form_factors", "relative_tolerance"});
    auto knownSurface = [&](const std::string& name, const std::string& where) {
        for (const Surface& s : scene.surfaces)
            if (s.name == name) return;
        check.error(where, "expected: no surface named \"" + name + "\"");
    };
    if (j.contains("radiosity")) {
        const std::string p = child(pointer, "radiosity");
        check.object(j["radiosity"], p, "expected.radiosity");
        for (const auto& item : j["radiosity"].items()) {
            knownSurface(item.key(), child(p, item.key()));
            scene.expected.radiosity.push_back(
                {item.key(), check.rgb(item.value(), child(p, item.key()), "expected radiosity")});
        }
    }
    if (j.contains("form_factors")) {
        const std::string p = child(pointer, "form_factors");
        check.array(j["form_factors"], p, "expected.form_factors");
        for (std::size_t k = 0; k < j["form_factors"].size(); ++k) {
            const Json& f = j["form_factors"][k];
            const std::string fp = child(p, k);
            check.object(f, fp, "an expected form factor");
            check.keys(f, fp, "an expected form factor", {"from", "to", "value"});
            for (const char* key : {"from", "to", "value"})
                if (!f.contains(key)) check.error(fp, std::string("an expected form factor needs \"") + key + "\"");
            Expected::SurfaceFormFactor entry{check.string(f["from"], child(fp, "from"), "from"),
                                              check.string(f["to"], child(fp, "to"), "to"),
                                              check.number(f["value"], child(fp, "value"), "value")};
            knownSurface(entry.from, child(fp, "from"));
            knownSurface(entry.to, child(fp, "to"));
            scene.expected.form_factors.push_back(entry);
        }
    }
    if (j.contains("relative_tolerance"))
        scene.expected.relative_tolerance =
            check.number(j["relative_tolerance"], child(pointer, "relative_tolerance"), "relative_tolerance");
}

}  // namespace

Scene loadJsonScene(const std::string& path) {
    const std::string text = readTextFile(path);
    const char* furthest = text.data();
    LineRecordingSax sax(text, &furthest);
    const bool ok = Json::sax_parse(CountingIterator(text.data(), &furthest),
                                    CountingIterator(text.data() + text.size(), &furthest), &sax);
    if (!ok || !sax.error.empty())
        fail({path, sax.error_line}, sax.error.empty() ? "cannot parse JSON" : sax.error);

    const Checker check(path, sax.lines);
    const Json& root = sax.root;
    if (!root.is_object())
        check.error("", "a scene file must hold one JSON object {...}, not " + Checker::typeName(root));
    check.keys(root, "", "the scene file",
               {"description", "obj", "surfaces", "camera", "pipeline", "expected", "materials", "textures", "units"});

    Scene scene;
    // An OBJ file, inline surfaces, or both (an OBJ model with a light added in the scene
    // file); "materials" changes the OBJ file's materials by name.
    const bool has_obj = root.contains("obj"), has_surfaces = root.contains("surfaces");
    if (!has_obj && !has_surfaces)
        fail({path, 0}, "the scene needs \"obj\": \"file.obj\" or \"surfaces\": [...] (or both)");
    if (root.contains("materials") && !has_obj)
        check.error("/materials", "\"materials\" overrides the materials of an OBJ file by name; this scene has no "
                                  "\"obj\" (give inline surfaces their values directly)");
    if (root.contains("textures") && !has_obj)
        check.error("/textures", "\"textures\" says whether an OBJ file's map_Kd textures are used; this scene has "
                                 "no \"obj\"");
    if (has_obj) {
        const std::string relative = check.string(root["obj"], "/obj", "obj");
        const std::string obj_path = joinPath(directoryOf(path), relative);
        std::error_code ec;
        if (std::filesystem::exists(obj_path, ec) && !std::filesystem::is_regular_file(obj_path, ec))
            check.error("/obj", "OBJ file '" + relative + "' is not a regular file (looked for '" +
                                    obj_path + "')");
        if (!isReadableFile(obj_path))
            check.error("/obj", "cannot open OBJ file '" + relative + "' (looked for '" +
                                    obj_path + "')");
        // "textures": false uses each material's Kd alone (map_Kd not read).
        bool textures = true;
        if (root.contains("textures")) {
            if (!root["textures"].is_boolean())
                check.error("/textures", "textures must be true or false (false: Kd alone, map_Kd not read), not " +
                                             Checker::typeName(root["textures"]));
            textures = root["textures"].get<bool>();
        }
        ObjMaterials materials;
        scene = loadObjScene(obj_path, &materials, textures);
        if (root.contains("materials")) readMaterials(check, root["materials"], "/materials", materials, scene);
    }
    if (has_surfaces) readSurfaces(check, root["surfaces"], "/surfaces", scene);

    if (root.contains("units")) {
        scene.units = check.string(root["units"], "/units", "units");
        if (metresPerUnit(scene.units) == 0.0)
            check.error("/units", "units \"" + scene.units + "\" is not one of m, cm, mm, in, ft");
    }
    if (root.contains("description"))
        scene.description = check.string(root["description"], "/description", "description");
    if (root.contains("camera")) scene.camera = readCamera(check, root["camera"], "/camera");

    if (root.contains("pipeline")) {
        const Json& jp = root["pipeline"];
        check.object(jp, "/pipeline", "pipeline");
        check.keys(jp, "/pipeline", "pipeline", {"mesher", "form_factors", "solver"});
        if (jp.contains("mesher"))
            scene.pipeline.mesher = kernelSpec(check, jp["mesher"], "/pipeline/mesher", "pipeline.mesher");
        if (jp.contains("form_factors"))
            scene.pipeline.form_factors = kernelSpec(check, jp["form_factors"],
                                                     "/pipeline/form_factors", "pipeline.form_factors");
        if (jp.contains("solver"))
            scene.pipeline.solver = kernelSpec(check, jp["solver"], "/pipeline/solver", "pipeline.solver");
        // Kernels and parameters are checked later (against the registry): keep the lines.
        scene.pipeline.mesher_line = check.at("/pipeline/mesher").line;
        scene.pipeline.form_factors_line = check.at("/pipeline/form_factors").line;
        scene.pipeline.solver_line = check.at("/pipeline/solver").line;
    }

    if (root.contains("expected")) readExpected(check, root["expected"], "/expected", scene);

    scene.name = fileStem(path);
    scene.path = path;
    return scene;
}

}  // namespace rad::scene_detail
