#include "lessons/lesson.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "accuracy/reference.h"
#include "core/display.h"
#include "core/driver.h"
#include "core/errors.h"
#include "lessons/json_lines.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace rad::lessons {

Language parseLanguage(const std::string& text) {
    if (text == "en") return Language::en;
    if (text == "cs") return Language::cs;
    throw UserError("--lang: unknown language '" + text + "'; valid: en, cs");
}

const char* code(Language language) { return language == Language::cs ? "cs" : "en"; }

const std::vector<RunFunction>& runFunctions() {
    static const std::vector<RunFunction> table{
        {"elements", {}, "elements()", "N, the number of elements of the mesh"},
        {"iterations", {}, "iterations()", "iterations taken so far (sweeps, rows or shots; 1 for direct)"},
        {"converged", {}, "converged()", "1 when the solve reached its tolerance, else 0"},
        {"residual", {}, "residual()", "the relative residual sum_i A_i |E + rho F B - B|_i / sum_i A_i E_i now"},
        {"unshot", {}, "unshot()", "unshot power sum_i A_i dB_i relative to the emitted power (shooting solvers)"},
        {"time", {"mesh", "form_factors", "solve", "total"}, "time(STAGE)", "seconds the driver spent in a stage"},
        {"error", {"worst_face", "mean_face", "worst_surface", "mean_surface", "probes", "probes_flat", "probes_max"}, "error(KIND)",
         "the true error against the scene's reference (accuracy/error_measure.h): worst face (a surface's "
         "connected set of coplanar polygons; the worst surface where the reference has no faces), area-weighted mean "
         "face error (the surfaces' where it has none), worst surface, area-weighted "
         "mean surface, mean probe error of the Gouraud (smooth; with the step's \"display\": that kernel's) or flat "
         "display, largest probe error (smooth or the step's display)"},
        {"surface_error", {}, "surface_error(SURFACE)",
         "one surface's error against the scene's reference: max_c |B_Sc - R_Sc| / R_Sc of its area means"},
        {"radiosity", {}, "radiosity(SURFACE [, r|g|b])", "area-weighted mean radiosity of a surface, W/m^2 (mean of the channels)"},
        {"unshot_share", {}, "unshot_share(FRACTION)",
         "the share of the unshot power held by the top FRACTION of the elements (0.02: the top 2%)"},
        {"form_factor_error", {}, "form_factor_error()",
         "relative error of this F against the exact kernel's on the same mesh, sqrt(sum (F - F_exact)^2 / sum F_exact^2)"},
        {"missed_pairs", {}, "missed_pairs()", "share of the pairs with F_exact > 0 that this kernel gives F_ij = 0"},
        {"closure_error", {}, "closure_error()", "max_i |sum_j F_ij - 1| (0 in a closed scene)"},
        {"reciprocity_error", {}, "reciprocity_error()", "max over pairs of |A_i F_ij - A_j F_ji| / max(A_i F_ij, A_j F_ji)"},
        {"x", {}, "x()", "the value of the series step's current run"},
        {"edit_iterations", {}, "edit_iterations()",
         "iterations since the last edit action (the reconvergence; 0 when the solve restarted from B = E)"},
        {"edit_time", {}, "edit_time()", "seconds from the last edit action through the actions after it (wall clock)"},
        {"solver_statistic", {}, "solver_statistic(NAME)",
         "a number of the solver's statistics (run.json's solver_statistics: hierarchical's leaves, links, nodes, ...)"},
        {"links", {}, "links(LEVEL)",
         "a hierarchical solver's links whose finer end is at quadtree level LEVEL (0: the input mesh's elements)"},
        {"link_share", {}, "link_share(D_MIN, D_MAX, MAX_LEVEL)",
         "over every element's links (its own and its ancestors'), those to a node D_MIN <= d < D_MAX away (centre to "
         "centre, scene units): the share whose finer end is at level MAX_LEVEL or coarser"},
    };
    return table;
}

std::string seriesText(const json& x) {
    if (x.is_string()) return x.get<std::string>();
    if (x.is_number_integer()) return std::to_string(x.get<long long>());
    return x.dump();  // the shortest text that reads back as the same double
}

std::string substitute(const std::string& text, const json& x) {
    std::string out = text;
    const std::string value = seriesText(x);
    for (std::size_t at = out.find("{x}"); at != std::string::npos; at = out.find("{x}", at + value.size()))
        out.replace(at, 3, value);
    return out;
}

namespace {

// Reads one lesson file: the parsed JSON, its line map, and "FILE:LINE: path: what" errors.
class Reader {
public:
    explicit Reader(const fs::path& file) : file_(file.string()) {
        std::ifstream in(file);
        if (!in) throw UserError(file_ + ": cannot read the lesson file");
        std::stringstream buffer;
        buffer << in.rdbuf();
        text_ = buffer.str();
        try {
            json_ = json::parse(text_);
        } catch (const json::parse_error& e) {
            const std::size_t byte = std::min<std::size_t>(e.byte, text_.size());
            const int line = 1 + int(std::count(text_.begin(), text_.begin() + long(byte ? byte - 1 : 0), '\n'));
            throw UserError(file_ + ":" + std::to_string(line) + ": not valid JSON (" + e.what() + ")");
        }
        lines_ = JsonLines(text_);
    }

    const json& root() const { return json_; }
    int line(const std::string& pointer) const { return lines_.line(pointer); }
    // "FILE:LINE: label" of a pointer.
    std::string where(const std::string& pointer, const std::string& label) const {
        return file_ + ":" + std::to_string(lines_.line(pointer)) + (label.empty() ? "" : ": " + label);
    }
    [[noreturn]] void fail(const std::string& pointer, const std::string& label, const std::string& what) const {
        throw UserError(where(pointer, label) + ": " + what);
    }
    void keys(const json& object, const std::string& pointer, const std::string& label,
              const std::vector<std::string>& valid) const {
        if (!object.is_object()) fail(pointer, label, "must be an object {...}");
        for (const auto& item : object.items()) {
            if (std::find(valid.begin(), valid.end(), item.key()) != valid.end()) continue;
            std::string list;
            for (const std::string& v : valid) list += (list.empty() ? "" : ", ") + v;
            fail(pointer + "/" + pointerToken(item.key()), label, "unknown key \"" + item.key() + "\"; valid keys: " + list);
        }
    }
    Text text(const json& object, const std::string& pointer, const std::string& label) const {
        if (!object.is_object()) fail(pointer, label, "must be an object {\"en\": \"...\", \"cs\": \"...\"}");
        keys(object, pointer, label, {"en", "cs"});
        Text out;
        for (const char* language : {"en", "cs"}) {
            if (!object.contains(language) || !object[language].is_string() || object[language].get<std::string>().empty())
                fail(pointer, label, std::string("needs \"") + language + "\" (a non-empty string): every text is in English and Czech");
            (std::string(language) == "en" ? out.en : out.cs) = object[language].get<std::string>();
        }
        return out;
    }

private:
    std::string file_, text_;
    json json_;
    JsonLines lines_;
};

bool isName(const std::string& name) {
    if (name.empty() || !(std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_')) return false;
    for (char c : name)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
    return name != "and" && name != "or" && name != "not" && name != "within";
}

const RunFunction* findRunFunction(const std::string& name) {
    for (const RunFunction& f : runFunctions())
        if (f.name == name) return &f;
    return nullptr;
}

std::string runFunctionList() {
    std::string out;
    for (const RunFunction& f : runFunctions()) out += (out.empty() ? "" : ", ") + f.signature;
    return out;
}

// What a measure's expression may use, while the lesson is checked.
struct Scope {
    std::map<std::string, bool> quantities;  // name -> is a series
    std::vector<std::shared_ptr<const Scene>> scenes;  // the scenes the step runs on
    bool in_series = false;
};

std::string wordOf(const Node& node) {
    if (node.kind == Node::Kind::Name || node.kind == Node::Kind::Word) return node.text;
    return "";
}

// The names and run functions an expression uses exist; `run`: run functions allowed.
void checkExpression(const Expression& e, const Scope& scope, bool run, const std::string& where,
                     const std::map<std::string, bool>& same_step = {}) {
    for (const std::string& name : namesIn(*e.root())) {
        if (scope.quantities.count(name) || same_step.count(name)) continue;
        std::string known;
        for (const auto& [q, series] : scope.quantities) known += (known.empty() ? "" : ", ") + q;
        for (const auto& [q, series] : same_step) known += (known.empty() ? "" : ", ") + q;
        throw UserError(where + ": unknown quantity '" + name + "' in \"" + e.text() + "\"; measured before it: " +
                        (known.empty() ? "none" : known));
    }
    for (const Node* call : externalCallsIn(*e.root())) {
        const RunFunction* f = findRunFunction(call->text);
        if (!f)
            throw UserError(where + ": unknown function '" + call->text + "' in \"" + e.text() + "\"; functions: " +
                            builtinFunctionList() + (run ? "; of the run: " + runFunctionList() : ""));
        if (!run)
            throw UserError(where + ": '" + call->text + "()' measures a run; use it in a step's \"measure\", not in \"" +
                            e.text() + "\"");
        const std::size_t n = call->args.size();
        auto argument = [&](const std::string& what) {
            throw UserError(where + ": " + f->signature + ": " + what + " in \"" + e.text() + "\"");
        };
        if (!f->words.empty()) {
            if (n != 1) argument("takes one word");
            const std::string w = wordOf(*call->args[0]);
            if (std::find(f->words.begin(), f->words.end(), w) == f->words.end()) {
                std::string list;
                for (const std::string& v : f->words) list += (list.empty() ? "" : ", ") + v;
                argument("unknown word '" + w + "'; valid: " + list);
            }
            if (f->name == "error")
                for (const auto& scene : scope.scenes)
                    if (!fs::exists(defaultReferencePath(*scene)))
                        argument("the scene " + scene->path + " has no reference (" + defaultReferencePath(*scene).string() +
                                 "; `radiosity reference` makes one)");
        } else if (f->name == "radiosity" || f->name == "surface_error") {
            if (f->name == "surface_error" && n != 1) argument("takes one surface");
            if (n < 1 || n > 2) argument("takes a surface and optionally a channel r, g or b");
            if (f->name == "surface_error")
                for (const auto& scene : scope.scenes)
                    if (!fs::exists(defaultReferencePath(*scene)))
                        argument("the scene " + scene->path + " has no reference (" + defaultReferencePath(*scene).string() +
                                 "; `radiosity reference` makes one)");
            const std::string surface = wordOf(*call->args[0]);
            for (const auto& scene : scope.scenes) {
                bool found = false;
                std::string list;
                for (const Surface& s : scene->surfaces) {
                    found = found || s.name == surface;
                    list += (list.empty() ? "" : ", ") + s.name;
                }
                if (!found) argument("no surface '" + surface + "' in " + scene->path + "; its surfaces: " + list);
            }
            if (n == 2 && wordOf(*call->args[1]) != "r" && wordOf(*call->args[1]) != "g" && wordOf(*call->args[1]) != "b")
                argument("the channel is r, g or b");
        } else if (f->name == "solver_statistic") {
            if (n != 1 || wordOf(*call->args[0]).empty()) argument("takes the name of one statistic");
        } else if (f->name == "links") {
            if (n != 1 || call->args[0]->kind != Node::Kind::Number || call->args[0]->number < 0 ||
                call->args[0]->number != std::floor(call->args[0]->number))
                argument("takes one level, a whole number >= 0");
        } else if (f->name == "link_share") {
            if (n != 3 || std::any_of(call->args.begin(), call->args.end(), [](const auto& a) { return a->kind != Node::Kind::Number; }) ||
                !(call->args[0]->number >= 0 && call->args[1]->number > call->args[0]->number) || call->args[2]->number < 0 ||
                call->args[2]->number != std::floor(call->args[2]->number))
                argument("takes two distances 0 <= D_MIN < D_MAX and a level, a whole number >= 0");
        } else if (f->name == "unshot_share") {
            if (n != 1 || call->args[0]->kind != Node::Kind::Number || !(call->args[0]->number > 0 && call->args[0]->number <= 1))
                argument("takes one number in (0, 1]");
        } else if (n != 0) {
            argument("takes no argument");
        }
        if (f->name == "x" && !scope.in_series) argument("only in a step with a \"series\"");
    }
}

Camera readCamera(const Reader& r, const json& j, const std::string& pointer, const std::string& label) {
    r.keys(j, pointer, label, {"position", "look_at", "up", "vertical_fov_degrees"});
    Camera camera;
    auto vec = [&](const char* key, Vec3& out) {
        if (!j.contains(key)) return;
        const json& v = j[key];
        if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
            r.fail(pointer + "/" + key, label + "." + key, "must be [x, y, z]");
        out = Vec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    };
    vec("position", camera.position);
    vec("look_at", camera.look_at);
    vec("up", camera.up);
    if (j.contains("vertical_fov_degrees")) {
        if (!j["vertical_fov_degrees"].is_number() || !(j["vertical_fov_degrees"].get<double>() > 1) ||
            !(j["vertical_fov_degrees"].get<double>() < 179))
            r.fail(pointer + "/vertical_fov_degrees", label, "vertical_fov_degrees must be a number in (1, 179)");
        camera.vertical_fov_degrees = j["vertical_fov_degrees"].get<double>();
    }
    return camera;
}

std::vector<std::string> nameList(const Reader& r, const json& j, const std::string& pointer, const std::string& label) {
    std::vector<std::string> out;
    if (j.is_string()) return {j.get<std::string>()};
    if (!j.is_array() || j.empty()) r.fail(pointer, label, "must be a name or a non-empty array of names");
    for (const json& v : j) {
        if (!v.is_string()) r.fail(pointer, label, "must hold names (strings)");
        out.push_back(v.get<std::string>());
    }
    return out;
}

Show readShow(const Reader& r, const json& j, const std::string& pointer, const std::string& label, const Scope& scope,
              const std::map<std::string, bool>& this_step) {
    r.keys(j, pointer, label,
           {"views", "point_at", "colouring", "display", "camera", "exposure", "iterations", "runs", "chart", "title",
            "width", "height"});
    Show show;
    auto word = [&](const char* key, const std::vector<std::string>& valid, std::string& out) {
        if (!j.contains(key)) return;
        const std::string p = pointer + "/" + key;
        if (!j[key].is_string() || std::find(valid.begin(), valid.end(), j[key].get<std::string>()) == valid.end()) {
            std::string list;
            for (const std::string& v : valid) list += (list.empty() ? "" : ", ") + v;
            r.fail(p, label + "." + key, "must be one of " + list);
        }
        out = j[key].get<std::string>();
    };
    const std::vector<std::string> views{"scene", "form_factors", "convergence", "chart"};
    if (j.contains("views")) {
        show.views = nameList(r, j["views"], pointer + "/views", label + ".views");
        for (const std::string& v : show.views)
            if (std::find(views.begin(), views.end(), v) == views.end())
                r.fail(pointer + "/views", label + ".views", "unknown view '" + v + "'; valid: scene, form_factors, convergence, chart");
    }
    word("point_at", views, show.point_at);
    if (!show.point_at.empty() && std::find(show.views.begin(), show.views.end(), show.point_at) == show.views.end())
        r.fail(pointer + "/point_at", label + ".point_at", "points at '" + show.point_at + "', which is not in \"views\"");
    word("colouring", {"radiosity", "unshot", "form_factors", "elements", "error_estimate", "links"}, show.colouring);
    if (j.contains("display")) {
        // flat, smooth (Gouraud), or a display kernel's SPEC, checked against its registry.
        const std::string p = pointer + "/display", l = label + ".display";
        if (!j["display"].is_string()) r.fail(p, l, "must be flat, smooth or a display kernel SPEC (e.g. final_gather:samples=32)");
        show.display = j["display"].get<std::string>();
        if (show.display != "flat" && show.display != "smooth") {
            try {
                chooseDisplay(show.display, "display");
            } catch (const UserError& e) {
                r.fail(p, l, std::string(e.what()) + " (or flat, smooth)");
            }
        }
    }
    if (j.contains("camera")) show.camera = readCamera(r, j["camera"], pointer + "/camera", label + ".camera");
    if (j.contains("exposure")) {
        if (!j["exposure"].is_number() || !(j["exposure"].get<double>() > 0))
            r.fail(pointer + "/exposure", label + ".exposure", "must be a positive number");
        show.exposure = j["exposure"].get<double>();
    }
    if (j.contains("iterations")) {
        if (!j["iterations"].is_array() || j["iterations"].empty())
            r.fail(pointer + "/iterations", label + ".iterations", "must be a non-empty array of iteration numbers");
        for (const json& k : j["iterations"]) {
            if (!k.is_number_integer() || k.get<long>() < 0)
                r.fail(pointer + "/iterations", label + ".iterations", "iteration numbers are integers >= 0");
            show.iterations.push_back(k.get<long>());
        }
    }
    if (j.contains("runs")) show.runs = nameList(r, j["runs"], pointer + "/runs", label + ".runs");
    for (const char* key : {"width", "height"}) {
        if (!j.contains(key)) continue;
        if (!j[key].is_number_integer() || j[key].get<int>() < 64 || j[key].get<int>() > 2000)
            r.fail(pointer + "/" + key, label + "." + key, "must be an integer in [64, 2000] (pixels)");
        (std::string(key) == "width" ? show.width : show.height) = j[key].get<int>();
    }
    if (j.contains("title")) show.title = r.text(j["title"], pointer + "/title", label + ".title");
    if (j.contains("chart")) {
        const json& c = j["chart"];
        const std::string p = pointer + "/chart", l = label + ".chart";
        r.keys(c, p, l, {"x", "y", "log_x", "log_y", "fit", "title", "x_label", "y_label"});
        ChartSpec chart;
        if (!c.contains("x") || !c["x"].is_string()) r.fail(p, l, "needs \"x\", the name of a measured series");
        if (!c.contains("y")) r.fail(p, l, "needs \"y\", a measured series or an array of them");
        chart.x = c["x"].get<std::string>();
        chart.y = nameList(r, c["y"], p + "/y", l + ".y");
        std::vector<std::string> all = chart.y;
        all.push_back(chart.x);
        for (const std::string& name : all) {
            const auto before = scope.quantities.find(name);
            const auto here = this_step.find(name);
            const bool series = (before != scope.quantities.end() && before->second) ||
                                (here != this_step.end() && here->second);
            if (!series) r.fail(p, l, "'" + name + "' is not a series measured by this step or an earlier one");
        }
        for (const char* key : {"log_x", "log_y", "fit"}) {
            if (!c.contains(key)) continue;
            if (!c[key].is_boolean()) r.fail(p + "/" + key, l + "." + key, "must be true or false");
            const bool v = c[key].get<bool>();
            if (std::string(key) == "log_x") chart.log_x = v;
            else if (std::string(key) == "log_y") chart.log_y = v;
            else chart.fit = v;
        }
        if (c.contains("title")) chart.title = r.text(c["title"], p + "/title", l + ".title");
        if (c.contains("x_label")) chart.x_label = r.text(c["x_label"], p + "/x_label", l + ".x_label");
        if (c.contains("y_label")) chart.y_label = r.text(c["y_label"], p + "/y_label", l + ".y_label");
        show.chart = chart;
        if (std::find(show.views.begin(), show.views.end(), "chart") == show.views.end()) show.views.push_back("chart");
    }
    return show;
}

std::vector<Action> readActions(const Reader& r, const json& j, const std::string& pointer, const std::string& label) {
    if (!j.is_array()) r.fail(pointer, label, "must be an array of actions: \"run\", \"reset\", {\"step\": K}, "
                                              "{\"run_until\": {\"iteration\": K}} or {\"run_until\": {\"residual\": r}}, {\"pick\": ELEMENT}");
    std::vector<Action> out;
    for (std::size_t k = 0; k < j.size(); ++k) {
        const std::string p = pointer + "/" + std::to_string(k), l = label + "[" + std::to_string(k) + "]";
        const json& a = j[k];
        Action action;
        action.where = r.where(p, l);
        if (a.is_string()) {
            const std::string name = a.get<std::string>();
            if (name == "run") action.kind = Action::Kind::run;
            else if (name == "reset") action.kind = Action::Kind::reset;
            else r.fail(p, l, "unknown action \"" + name + "\"; valid: run, reset, {\"step\": K}, {\"run_until\": ...}, {\"pick\": ELEMENT}");
        } else if (a.is_object() && a.size() == 1) {
            const std::string key = a.begin().key();
            const json& v = a.begin().value();
            if (key == "step") {
                if (!v.is_number_integer() || v.get<long>() < 1) r.fail(p, l, "\"step\" takes a number of iterations >= 1");
                action.kind = Action::Kind::step;
                action.count = v.get<long>();
            } else if (key == "pick") {
                if (!v.is_number_integer() || v.get<long>() < 0) r.fail(p, l, "\"pick\" takes an element id >= 0");
                action.kind = Action::Kind::pick;
                action.element = v.get<long>();
            } else if (key == "run_until") {
                r.keys(v, p + "/run_until", l + ".run_until", {"iteration", "residual"});
                action.kind = Action::Kind::run_until;
                if (v.contains("iteration")) {
                    if (!v["iteration"].is_number_integer() || v["iteration"].get<long>() < 0)
                        r.fail(p, l, "\"iteration\" is an integer >= 0");
                    action.iteration = v["iteration"].get<long>();
                }
                if (v.contains("residual")) {
                    if (!v["residual"].is_number() || !(v["residual"].get<double>() > 0))
                        r.fail(p, l, "\"residual\" is a positive number");
                    action.residual = v["residual"].get<double>();
                }
                if (action.iteration < 0 && action.residual < 0) r.fail(p, l, "\"run_until\" needs \"iteration\" or \"residual\"");
            } else if (key == "edit") {
                r.keys(v, p + "/edit", l + ".edit", {"surface", "emission", "reflectance", "move"});
                action.kind = Action::Kind::edit;
                if (!v.contains("surface") || !v["surface"].is_string())
                    r.fail(p + "/edit", l + ".edit", "\"edit\" needs \"surface\": the name of a surface of the scene");
                action.surface = v["surface"].get<std::string>();
                auto triple = [&](const char* name, double lo, double hi) -> std::optional<Vec3> {
                    if (!v.contains(name)) return std::nullopt;
                    const json& t = v[name];
                    const std::string tp = p + "/edit/" + name, tl = l + ".edit." + name;
                    if (!t.is_array() || t.size() != 3 || !std::all_of(t.begin(), t.end(), [](const json& x) { return x.is_number(); }))
                        r.fail(tp, tl, "must be three numbers [r, g, b] (move: [x, y, z])");
                    const Vec3 out(t[0].get<double>(), t[1].get<double>(), t[2].get<double>());
                    for (int c = 0; c < 3; ++c)
                        if (!std::isfinite(out[c]) || out[c] < lo || out[c] > hi)
                            r.fail(tp, tl, std::string(name) + " out of range" +
                                               (std::isfinite(hi) ? " [0, 1]" : std::isfinite(lo) ? " (each >= 0)" : ""));
                    return out;
                };
                action.emission = triple("emission", 0.0, INFINITY);
                action.reflectance = triple("reflectance", 0.0, 1.0);
                action.move = triple("move", -INFINITY, INFINITY);
                if (!action.emission && !action.reflectance && !action.move)
                    r.fail(p + "/edit", l + ".edit", "\"edit\" needs \"emission\", \"reflectance\" or \"move\"");
            } else {
                r.fail(p + "/" + pointerToken(key), l, "unknown action \"" + key + "\"; valid: run, reset, step, run_until, pick, edit");
            }
        } else {
            r.fail(p, l, "an action is \"run\", \"reset\" or an object with one key (step, run_until, pick, edit)");
        }
        out.push_back(action);
    }
    return out;
}

std::vector<Measure> readMeasures(const Reader& r, const json& j, const std::string& pointer, const std::string& label,
                                  Scope& scope, bool run, std::map<std::string, bool>& this_step, bool series) {
    if (!j.is_object()) r.fail(pointer, label, "must be an object {\"NAME\": EXPRESSION, ...}");
    std::vector<Measure> out;
    // nlohmann::json keeps keys sorted; a step's measures are evaluated in the file's order.
    std::vector<std::pair<int, std::string>> ordered;
    for (const auto& item : j.items()) ordered.emplace_back(r.line(pointer + "/" + pointerToken(item.key())), item.key());
    std::stable_sort(ordered.begin(), ordered.end());
    for (const auto& [line, name] : ordered) {
        const std::string p = pointer + "/" + pointerToken(name), l = label + "." + name;
        const json& v = j[name];
        if (!isName(name)) r.fail(p, l, "a quantity's name is a word [A-Za-z_][A-Za-z0-9_]* (not and, or, not, within)");
        if (scope.quantities.count(name) || this_step.count(name))
            r.fail(p, l, "'" + name + "' is measured twice: every quantity of a lesson has its own name");
        Measure m;
        m.name = name;
        m.where = r.where(p, l);
        std::string text;
        if (v.is_string()) {
            text = v.get<std::string>();
        } else if (v.is_object()) {
            r.keys(v, p, l, {"value", "en", "cs"});
            if (!v.contains("value") || !v["value"].is_string()) r.fail(p, l, "needs \"value\", the expression measured");
            text = v["value"].get<std::string>();
            json words = v;
            words.erase("value");
            m.text = r.text(words, p, l);
        } else {
            r.fail(p, l, "is an expression (a string) or {\"value\": EXPRESSION, \"en\": ..., \"cs\": ...}");
        }
        m.expression = Expression::parse(text, m.where);
        checkExpression(m.expression, scope, run, m.where, this_step);
        this_step[name] = series;
        out.push_back(std::move(m));
    }
    return out;
}

}  // namespace

Lesson loadLesson(const fs::path& path) {
    Lesson lesson;
    lesson.file = fs::is_directory(path) ? path / "lesson.json" : path;
    if (!fs::exists(lesson.file)) throw UserError(lesson.file.string() + ": no such lesson file");
    lesson.folder = lesson.file.parent_path();
    lesson.slug = fs::absolute(lesson.folder).lexically_normal().filename().string();
    if (lesson.slug.empty()) lesson.slug = fs::absolute(lesson.folder).lexically_normal().parent_path().filename().string();
    if (lesson.slug.size() < 3 || !std::isdigit(static_cast<unsigned char>(lesson.slug[0])) ||
        !std::isdigit(static_cast<unsigned char>(lesson.slug[1])) || lesson.slug[2] != '_')
        throw UserError(lesson.file.string() + ": a lesson lives in a folder named NN_slug (e.g. 01_furnace), not '" +
                        lesson.slug + "'");
    lesson.number = std::stoi(lesson.slug.substr(0, 2));

    const Reader r(lesson.file);
    const json& root = r.root();
    if (!root.is_object()) r.fail("", "", "a lesson file is one JSON object {...}");
    r.keys(root, "", "", {"title", "narration", "seed", "threads", "steps", "claim"});
    if (!root.contains("title")) r.fail("", "", "needs \"title\": {\"en\": ..., \"cs\": ...}");
    lesson.title = r.text(root["title"], "/title", "title");
    if (root.contains("narration")) lesson.narration = r.text(root["narration"], "/narration", "narration");
    if (root.contains("seed")) {
        if (!root["seed"].is_number_unsigned()) r.fail("/seed", "seed", "must be an integer >= 0");
        lesson.seed = root["seed"].get<std::uint64_t>();
    }
    if (root.contains("threads")) {
        if (!root["threads"].is_number_integer() || root["threads"].get<int>() < 0 || root["threads"].get<int>() > 1024)
            r.fail("/threads", "threads", "must be an integer in [0, 1024] (0: every core)");
        lesson.threads = root["threads"].get<int>();
    }
    if (!root.contains("steps") || !root["steps"].is_array() || root["steps"].empty())
        r.fail("/steps", "steps", "\"steps\" (a non-empty array) is required");

    Scope scope;
    std::map<std::string, std::shared_ptr<const Scene>> scenes;  // by resolved path
    std::optional<std::string> scene_text;  // the current scene, as written (may hold "{x}")
    std::string scene_where;
    std::set<std::string> labels;
    auto sceneAt = [&](const std::string& text, const std::string& where) {
        const fs::path written = text;
        const fs::path resolved = (written.is_absolute() ? written : lesson.folder / written).lexically_normal();
        const std::string key = resolved.string();
        if (!scenes.count(key)) {
            if (!fs::exists(resolved)) throw UserError(where + ": no such scene file " + key);
            scenes[key] = std::make_shared<Scene>(loadScene(key));
        }
        return scenes[key];
    };

    for (std::size_t k = 0; k < root["steps"].size(); ++k) {
        const std::string p = "/steps/" + std::to_string(k), l = "steps[" + std::to_string(k) + "]";
        const json& s = root["steps"][k];
        r.keys(s, p, l,
               {"narration", "label", "pipeline", "series", "actions", "display", "show", "measure", "derive", "repeats"});
        Step step;
        step.where = r.where(p, l);
        if (!s.contains("narration")) r.fail(p, l, "needs \"narration\": {\"en\": ..., \"cs\": ...}");
        step.narration = r.text(s["narration"], p + "/narration", l + ".narration");
        if (s.contains("label")) {
            if (!s["label"].is_string() || s["label"].get<std::string>().empty()) r.fail(p + "/label", l + ".label", "must be a non-empty string");
            step.label = s["label"].get<std::string>();
            if (!labels.insert(step.label).second) r.fail(p + "/label", l + ".label", "label '" + step.label + "' is used twice");
        }
        if (s.contains("repeats")) {
            if (!s["repeats"].is_number_integer() || s["repeats"].get<int>() < 1 || s["repeats"].get<int>() > 20)
                r.fail(p + "/repeats", l + ".repeats", "must be an integer in [1, 20] (the runs made that many times)");
            step.repeats = s["repeats"].get<int>();
        }
        if (s.contains("series")) {
            if (!s["series"].is_array() || s["series"].empty())
                r.fail(p + "/series", l + ".series", "must be a non-empty array of values for {x}");
            for (const json& x : s["series"]) {
                if (!x.is_number() && !x.is_string()) r.fail(p + "/series", l + ".series", "values are numbers or strings");
                step.series.push_back(x);
            }
        }
        // The pipeline: each SPEC checked against its registry for every value of {x}.
        bool uses_x = false;
        std::vector<json> values = step.series.empty() ? std::vector<json>{json()} : step.series;
        if (s.contains("pipeline")) {
            const json& pj = s["pipeline"];
            const std::string pp = p + "/pipeline", pl = l + ".pipeline";
            r.keys(pj, pp, pl, {"scene", "mesher", "form_factors", "solver", "effects"});
            for (const char* key : {"scene", "mesher", "form_factors", "solver", "effects"}) {
                if (!pj.contains(key)) continue;
                if (!pj[key].is_string()) r.fail(pp + "/" + key, pl + "." + key, "must be a string");
                const std::string text = pj[key].get<std::string>();
                uses_x = uses_x || text.find("{x}") != std::string::npos;
                const std::string kw = key;
                (kw == "scene" ? step.pipeline.scene : kw == "mesher" ? step.pipeline.mesher
                 : kw == "form_factors" ? step.pipeline.form_factors : kw == "solver" ? step.pipeline.solver
                 : step.pipeline.effects) = text;
            }
            if (uses_x && step.series.empty()) r.fail(pp, pl, "uses {x} but the step has no \"series\"");
            if (step.pipeline.scene) {
                scene_text = *step.pipeline.scene;
                scene_where = r.where(pp + "/scene", pl + ".scene");
            }
            for (const json& x : values) {
                auto spec = [&](const std::optional<std::string>& text) {
                    return text ? std::optional<std::string>(x.is_null() ? *text : substitute(*text, x)) : std::nullopt;
                };
                if (auto m = spec(step.pipeline.mesher)) chooseKernel<Mesher>(*m, r.where(pp + "/mesher", pl + ".mesher"));
                if (auto f = spec(step.pipeline.form_factors))
                    chooseKernel<FormFactorKernel>(*f, r.where(pp + "/form_factors", pl + ".form_factors"));
                if (auto v = spec(step.pipeline.solver)) chooseKernel<Solver>(*v, r.where(pp + "/solver", pl + ".solver"));
                if (auto e = spec(step.pipeline.effects); e && *e != "auto" && *e != "all")
                    r.fail(pp + "/effects", pl + ".effects", "must be auto or all");
            }
        }
        if (!step.series.empty() && !uses_x) r.fail(p + "/series", l + ".series", "the step's pipeline does not use {x}");
        // The scenes this step runs on (a series may vary the scene).
        scope.scenes.clear();
        scope.in_series = !step.series.empty();
        if (scene_text) {
            for (const json& x : values)
                scope.scenes.push_back(sceneAt(x.is_null() ? *scene_text : substitute(*scene_text, x), scene_where));
        }
        if (s.contains("display")) {
            // The display kernel that the step's probe errors measure through.
            if (!s["display"].is_string()) r.fail(p + "/display", l + ".display", "must be a display kernel SPEC (e.g. final_gather:samples=256)");
            step.display = s["display"].get<std::string>();
            try {
                chooseDisplay(step.display, "display");
            } catch (const UserError& e) {
                r.fail(p + "/display", l + ".display", e.what());
            }
        }
        if (s.contains("actions")) step.actions = readActions(r, s["actions"], p + "/actions", l + ".actions");
        for (std::size_t k = 0; k < step.actions.size(); ++k) {
            // An edit names a surface of the scene it runs on.
            const Action& a = step.actions[k];
            if (a.kind != Action::Kind::edit) continue;
            for (const auto& scene : scope.scenes) {
                std::string list;
                bool found = false;
                for (const Surface& surface : scene->surfaces) {
                    found = found || surface.name == a.surface;
                    list += (list.empty() ? "" : ", ") + surface.name;
                }
                if (!found)
                    r.fail(p + "/actions/" + std::to_string(k), l + ".actions[" + std::to_string(k) + "]",
                           "no surface '" + a.surface + "' in " + scene->path + " to edit; its surfaces: " + list);
            }
        }
        const bool runs = !step.actions.empty() || s.contains("measure");
        if (runs && !scene_text) r.fail(p, l, "runs before any step has set \"pipeline\": {\"scene\": ...}");
        std::map<std::string, bool> this_step;
        if (s.contains("measure")) {
            if (!scene_text) r.fail(p + "/measure", l + ".measure", "measures before any step has set a scene");
            step.measure = readMeasures(r, s["measure"], p + "/measure", l + ".measure", scope, true, this_step,
                                        !step.series.empty());
        }
        if (s.contains("derive")) {
            // Derived after the step: its own measures are whole series by then.
            Scope after = scope;
            for (const auto& [name, series] : this_step) after.quantities[name] = series;
            std::map<std::string, bool> derived;
            step.derive = readMeasures(r, s["derive"], p + "/derive", l + ".derive", after, false, derived, false);
            for (const auto& [name, series] : derived) this_step[name] = false;
        }
        if (s.contains("show")) step.show = readShow(r, s["show"], p + "/show", l + ".show", scope, this_step);
        for (const Measure& m : step.measure) lesson.quantities.emplace_back(m.name, !step.series.empty());
        for (const Measure& m : step.derive) lesson.quantities.emplace_back(m.name, false);
        for (const auto& [name, series] : this_step) scope.quantities[name] = series;
        if (step.show.colouring == "form_factors" &&
            std::none_of(step.actions.begin(), step.actions.end(), [](const Action& a) { return a.kind == Action::Kind::pick; }))
            r.fail(p + "/show", l + ".show", "colouring form_factors shows the row F_i* of a picked element: add {\"pick\": ELEMENT}");
        if (step.show.colouring == "links" &&
            std::none_of(step.actions.begin(), step.actions.end(), [](const Action& a) { return a.kind == Action::Kind::pick; }))
            r.fail(p + "/show", l + ".show", "colouring links shows the links of a picked element: add {\"pick\": ELEMENT}");
        lesson.steps.push_back(std::move(step));
    }

    if (!root.contains("claim")) r.fail("", "", "needs \"claim\": {\"check\": EXPRESSION, \"en\": ..., \"cs\": ...}");
    const json& c = root["claim"];
    r.keys(c, "/claim", "claim", {"check", "en", "cs"});
    if (!c.contains("check") || !c["check"].is_string()) r.fail("/claim", "claim", "needs \"check\", an expression over the measured quantities");
    lesson.claim.where = r.where("/claim/check", "claim.check");
    lesson.claim.check = Expression::parse(c["check"].get<std::string>(), lesson.claim.where);
    json words = c;
    words.erase("check");
    lesson.claim.text = r.text(words, "/claim", "claim");
    checkExpression(lesson.claim.check, scope, false, lesson.claim.where);
    return lesson;
}

std::vector<fs::path> listLessons(const fs::path& root) {
    std::vector<fs::path> out;
    if (!fs::is_directory(root)) return out;
    for (const auto& entry : fs::directory_iterator(root)) {
        const std::string name = entry.path().filename().string();
        if (entry.is_directory() && name.size() > 3 && std::isdigit(static_cast<unsigned char>(name[0])) &&
            std::isdigit(static_cast<unsigned char>(name[1])) && name[2] == '_' && fs::exists(entry.path() / "lesson.json"))
            out.push_back(entry.path());
    }
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace rad::lessons
