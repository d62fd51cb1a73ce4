// sandbox-screenshot-check: the pixel checks of the sandbox's gui tests.
//
//   sandbox-screenshot-check SHOT.png SHOT.json [--elements elements.csv]
//       [--expect-pipelines N] [--expect-compare] [--expect-iteration N]
//       [--expect-solver PREFIX] [--expect-picked ID] [--expect-solves N]
//       [--expect-form-factor-generation N] [--expect-view NAME]...
//       [--expect-figure-tiles N] [--expect-figure-png FILE]
//       [--expect-probe-moved ID X Y PIXELS] [--expect-scene-shown-within S]
//   sandbox-screenshot-check SHOT.png SHOT.json --print-central-probe
//
// SHOT.json is what the sandbox writes beside its screenshot in scripted mode: each view's
// rectangle, the pipelines' state and the screen positions of the visible elements of scene
// view A ("probes"). Checks:
//   * every view's rectangle is rendered: not blank (the pixels vary) and not black;
//   * with --elements (the sandbox's export of the same iteration): the red wall is red-
//     dominant and the green wall green-dominant, both on screen and in the data; the floor
//     next to the blocks (their shadows) is darker than the open floor, on screen and in the
//     data (the closest third of the visible floor elements against the farthest third);
//     and the screen follows the data (correlation of luminances over all probes).
//   * with --expect-figure-tiles N: the figure layout is shown with N tiles, each one a
//     view ("figure_A_24") that is rendered (above), shows the snapshot of its iteration,
//     and, the lecture's point, pipeline B's first tile (progressive radiosity) is brighter
//     than pipeline A's (Gauss-Seidel one row at a time has lit a few elements only);
//   * with --expect-figure-png FILE: the exported figure is a PNG of the tiles' grid;
//   * with --expect-probe-moved ID X Y PIXELS: element ID is no longer drawn at window pixel
//     (X, Y): at least PIXELS away, or out of sight (the camera was orbited).
//   * with --expect-scene-shown-within S: the first frame that showed the mesh came at most S
//     seconds after the sandbox started (SHOT.json's first_scene_frame_s).
// --print-central-probe prints "ID X Y" of the visible element nearest the middle of scene
// view A, and checks nothing (the mouse test clicks there).
// Prints one line per check; exit 0 when all pass, 1 otherwise, 2 for unreadable input.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <stb_image.h>

namespace {

struct Picture {
    int w = 0, h = 0;
    std::vector<unsigned char> rgb;
    std::array<double, 3> at(int x, int y) const {
        x = std::clamp(x, 0, w - 1);
        y = std::clamp(y, 0, h - 1);
        const unsigned char* p = rgb.data() + (std::size_t(y) * w + x) * 3;
        return {double(p[0]), double(p[1]), double(p[2])};
    }
    // Mean over a 3 x 3 neighbourhood.
    std::array<double, 3> sample(double fx, double fy) const {
        std::array<double, 3> s{0, 0, 0};
        const int x = int(std::floor(fx)), y = int(std::floor(fy));
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const auto c = at(x + dx, y + dy);
                for (int k = 0; k < 3; ++k) s[std::size_t(k)] += c[std::size_t(k)] / 9.0;
            }
        return s;
    }
};

double luminance(const std::array<double, 3>& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; }

int failures = 0;
void report(bool ok, const std::string& what) {
    std::printf("%s  %s\n", ok ? "PASS" : "FAIL", what.c_str());
    if (!ok) ++failures;
}

std::string fmt(const char* format, double a, double b = 0, double c = 0, double d = 0) {
    char text[256];
    std::snprintf(text, sizeof text, format, a, b, c, d);
    return text;
}

struct ElementRow {
    std::string surface;
    double cx, cy, cz;
    std::array<double, 3> b;
};

std::map<long, ElementRow> readElements(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open file");
    std::string line;
    std::getline(in, line);  // header: id,surface,area,cx,cy,cz,nx,ny,nz,rho*,emission*,radiosity*
    std::map<long, ElementRow> out;
    while (std::getline(in, line)) {
        std::vector<std::string> f;
        std::stringstream s(line);
        std::string cell;
        while (std::getline(s, cell, ',')) f.push_back(cell);
        if (f.size() < 18) continue;
        ElementRow r;
        r.surface = f[1];
        r.cx = std::stod(f[3]);
        r.cy = std::stod(f[4]);
        r.cz = std::stod(f[5]);
        r.b = {std::stod(f[15]), std::stod(f[16]), std::stod(f[17])};
        out[std::stol(f[0])] = r;
    }
    return out;
}

void checkView(const Picture& pic, const std::string& name, const nlohmann::json& rect) {
    const int x0 = std::max(0, int(rect[0].get<double>())), y0 = std::max(0, int(rect[1].get<double>()));
    const int x1 = std::min(pic.w, int(rect[2].get<double>())), y1 = std::min(pic.h, int(rect[3].get<double>()));
    if (x1 - x0 < 8 || y1 - y0 < 8) {
        report(false, name + ": rectangle too small or outside the screenshot");
        return;
    }
    // Inset by 2 px so that window borders do not count.
    double sum = 0, sum2 = 0, n = 0, lit = 0;
    std::map<long, long> counts;
    for (int y = y0 + 2; y < y1 - 2; ++y)
        for (int x = x0 + 2; x < x1 - 2; ++x) {
            const auto c = pic.at(x, y);
            const double l = luminance(c);
            sum += l;
            sum2 += l * l;
            n += 1;
            lit += l > 24;
            ++counts[(long(c[0]) / 8) * 1024 + (long(c[1]) / 8) * 32 + long(c[2]) / 8];
        }
    const double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
    long mode = 0;
    for (const auto& [key, count] : counts) mode = std::max(mode, count);
    const double varied = 1.0 - double(mode) / n;  // share of pixels not of the commonest colour
    report(sd > 3 && varied > 0.02, name + fmt(": rendered, not blank (luminance sd %.1f, %.0f%% off the commonest colour)", sd, 100 * varied));
    report(lit / n > 0.05, name + fmt(": not black (%.0f%% of pixels with luminance > 24, mean %.1f)", 100 * lit / n, mean));
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: sandbox-screenshot-check SHOT.png SHOT.json [options]\n");
        return 2;
    }
    std::string elements_csv, expect_solver;
    long expect_pipelines = -1, expect_iteration = -1, expect_picked = -2, expect_solves = -1, expect_ffgen = -1;
    bool expect_compare = false;
    long expect_figure_tiles = -1;
    std::string expect_figure_png;
    std::vector<std::string> expect_views;
    bool print_central_probe = false;
    long moved_probe = -1;
    double moved_from_x = 0, moved_from_y = 0, moved_pixels = 0;
    double expect_scene_within = -1;
    for (int i = 3; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "sandbox-screenshot-check: %s needs a value\n", a.c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        if (a == "--elements") elements_csv = next();
        else if (a == "--expect-pipelines") expect_pipelines = std::stol(next());
        else if (a == "--expect-compare") expect_compare = true;
        else if (a == "--expect-iteration") expect_iteration = std::stol(next());
        else if (a == "--expect-solver") expect_solver = next();
        else if (a == "--expect-picked") expect_picked = std::stol(next());
        else if (a == "--expect-solves") expect_solves = std::stol(next());
        else if (a == "--expect-form-factor-generation") expect_ffgen = std::stol(next());
        else if (a == "--expect-view") expect_views.push_back(next());
        else if (a == "--expect-figure-tiles") expect_figure_tiles = std::stol(next());
        else if (a == "--expect-figure-png") expect_figure_png = next();
        else if (a == "--print-central-probe") print_central_probe = true;
        else if (a == "--expect-scene-shown-within") expect_scene_within = std::stod(next());
        else if (a == "--expect-probe-moved") {
            moved_probe = std::stol(next());
            moved_from_x = std::stod(next());
            moved_from_y = std::stod(next());
            moved_pixels = std::stod(next());
        }
        else {
            std::fprintf(stderr, "sandbox-screenshot-check: unknown option %s\n", a.c_str());
            return 2;
        }
    }
    Picture pic;
    int channels = 0;
    unsigned char* data = stbi_load(argv[1], &pic.w, &pic.h, &channels, 3);
    if (!data) {
        std::fprintf(stderr, "sandbox-screenshot-check: %s: cannot read the PNG\n", argv[1]);
        return 2;
    }
    pic.rgb.assign(data, data + std::size_t(pic.w) * pic.h * 3);
    stbi_image_free(data);
    nlohmann::json state;
    try {
        std::ifstream in(argv[2]);
        state = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "sandbox-screenshot-check: %s: %s\n", argv[2], e.what());
        return 2;
    }

    if (print_central_probe) {
        if (!state["views"].contains("scene") || state["probes"].empty()) {
            std::fprintf(stderr, "sandbox-screenshot-check: %s: no scene view or no visible element\n", argv[2]);
            return 1;
        }
        const auto& r = state["views"]["scene"];
        const double cx = 0.5 * (r[0].get<double>() + r[2].get<double>()), cy = 0.5 * (r[1].get<double>() + r[3].get<double>());
        const nlohmann::json* best = nullptr;
        double best_d = 1e300;
        for (const auto& p : state["probes"]) {
            const double d = std::hypot(p[1].get<double>() - cx, p[2].get<double>() - cy);
            if (d < best_d) best_d = d, best = &p;
        }
        std::printf("%ld %.0f %.0f\n", (*best)[0].get<long>(), (*best)[1].get<double>(), (*best)[2].get<double>());
        return 0;
    }
    if (moved_probe >= 0) {
        double distance = -1;  // -1: out of sight
        for (const auto& p : state["probes"])
            if (p[0].get<long>() == moved_probe)
                distance = std::hypot(p[1].get<double>() - moved_from_x, p[2].get<double>() - moved_from_y);
        report(!state["probes"].empty(), "scene view A still shows elements");
        report(distance < 0 || distance >= moved_pixels,
               distance < 0 ? fmt("element %.0f is out of sight (the camera moved)", double(moved_probe))
                            : fmt("element %.0f moved %.0f pixels on screen, expected >= %.0f", double(moved_probe),
                                  distance, moved_pixels));
    }

    // Every view the app says it showed, and those the test expects.
    for (const std::string& v : expect_views) report(state["views"].contains(v), "view '" + v + "' is shown");
    for (const auto& [name, rect] : state["views"].items()) checkView(pic, name, rect);

    if (expect_figure_tiles >= 0) {
        const bool shown = state.contains("figure") && state["figure"].is_array();
        report(shown && long(state["figure"].size()) == expect_figure_tiles,
               fmt("figure layout shown with %.0f tiles, expected %.0f", shown ? double(state["figure"].size()) : 0.0,
                   double(expect_figure_tiles)));
        std::map<std::string, double> mean;  // "A_1" -> mean luminance of the tile
        if (shown)
            for (const auto& t : state["figure"]) {
                const std::string view = t["view"].get<std::string>();
                report(state["views"].contains(view), "figure tile " + view + " is a view");
                report(t["shown_iteration"].get<long>() == t["iteration"].get<long>(),
                       view + fmt(": shows iteration %.0f, expected %.0f", double(t["shown_iteration"].get<long>()),
                                  double(t["iteration"].get<long>())));
                if (!state["views"].contains(view)) continue;
                const auto& r = state["views"][view];
                double sum = 0, n = 0;
                for (int y = int(r[1].get<double>()) + 2; y < int(r[3].get<double>()) - 2; ++y)
                    for (int x = int(r[0].get<double>()) + 2; x < int(r[2].get<double>()) - 2; ++x) {
                        sum += luminance(pic.at(x, y));
                        n += 1;
                    }
                mean[view.substr(7)] = n > 0 ? sum / n : 0;
            }
        if (shown && !state["figure"].empty()) {
            const std::string first = std::to_string(state["figure"][0]["iteration"].get<long>());
            if (mean.count("A_" + first) && mean.count("B_" + first))
                report(mean["B_" + first] > 1.2 * mean["A_" + first],
                       fmt("iteration %.0f: B's tile brighter than A's (mean luminance %.1f vs %.1f)", std::stod(first),
                           mean["B_" + first], mean["A_" + first]));
        }
    }
    if (!expect_figure_png.empty()) {
        int w = 0, h = 0, c = 0;
        unsigned char* fig = stbi_load(expect_figure_png.c_str(), &w, &h, &c, 3);
        report(fig && w > h && w >= 400, fmt("the exported figure is a PNG of %.0f x %.0f pixels", w, h));
        if (fig) stbi_image_free(fig);
    }

    const auto& pipelines = state["pipelines"];
    if (expect_pipelines >= 0)
        report(long(pipelines.size()) == expect_pipelines, fmt("%.0f pipeline(s), expected %.0f", double(pipelines.size()), double(expect_pipelines)));
    if (expect_compare) report(state["compare"].get<bool>(), "compare mode is on");
    for (const auto& p : pipelines) {
        const std::string label = p["label"].get<std::string>();
        report(p["error"].get<std::string>().empty(), label + ": no error (" + p["error"].get<std::string>() + ")");
        if (expect_iteration >= 0)
            report(p["shown_iteration"].get<long>() == expect_iteration,
                   label + fmt(": shows iteration %.0f, expected %.0f", double(p["shown_iteration"].get<long>()), double(expect_iteration)));
    }
    if (!pipelines.empty()) {
        const auto& a = pipelines[0];
        if (!expect_solver.empty())
            report(a["solver"].get<std::string>().rfind(expect_solver, 0) == 0, "A's solver is " + a["solver"].get<std::string>());
        if (expect_picked >= -1)
            report(a["picked"].get<long>() == expect_picked, fmt("A's picked element is %.0f, expected %.0f", double(a["picked"].get<long>()), double(expect_picked)));
        if (expect_solves >= 0)
            report(a["solves"].get<long>() >= expect_solves, fmt("A solved %.0f times, expected >= %.0f", double(a["solves"].get<long>()), double(expect_solves)));
        if (expect_scene_within >= 0) {
            const double first = state.value("first_scene_frame_s", -1.0);
            report(first >= 0 && first <= expect_scene_within,
                   fmt("the first frame showing the scene came %.2f s after the start, expected <= %.1f s", first,
                       expect_scene_within));
        }
        if (expect_ffgen >= 0)
            report(a["form_factor_generation"].get<long>() == expect_ffgen,
                   fmt("A's form-factor matrix was built %.0f time(s), expected %.0f", double(a["form_factor_generation"].get<long>()), double(expect_ffgen)));
    }

    if (!elements_csv.empty()) {
        std::map<long, ElementRow> rows;
        try {
            rows = readElements(elements_csv);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "sandbox-screenshot-check: %s\n", e.what());
            return 2;
        }
        struct Probe {
            long id;
            std::array<double, 3> pixel;
        };
        std::map<std::string, std::vector<Probe>> by_surface;
        for (const auto& p : state["probes"]) {
            const long id = p[0].get<long>();
            if (!rows.count(id)) continue;
            by_surface[rows[id].surface].push_back({id, pic.sample(p[1].get<double>(), p[2].get<double>())});
        }
        auto meanPixel = [&](const std::vector<Probe>& ps) {
            std::array<double, 3> m{0, 0, 0};
            for (const Probe& p : ps)
                for (int k = 0; k < 3; ++k) m[std::size_t(k)] += p.pixel[std::size_t(k)] / double(ps.size());
            return m;
        };
        auto meanData = [&](const std::vector<Probe>& ps) {
            std::array<double, 3> m{0, 0, 0};
            for (const Probe& p : ps)
                for (int k = 0; k < 3; ++k) m[std::size_t(k)] += rows[p.id].b[std::size_t(k)] / double(ps.size());
            return m;
        };
        const auto& red = by_surface["red_wall"];
        const auto& green = by_surface["green_wall"];
        report(red.size() >= 3 && green.size() >= 3,
               fmt("red wall and green wall are visible (%.0f and %.0f elements probed)", double(red.size()), double(green.size())));
        if (!red.empty()) {
            const auto px = meanPixel(red), d = meanData(red);
            report(px[0] > 1.3 * px[1] && px[0] > 1.3 * px[2], fmt("red wall red-dominant on screen (mean RGB %.0f %.0f %.0f)", px[0], px[1], px[2]));
            report(d[0] > d[1] && d[0] > d[2], fmt("red wall red-dominant in the export (B = %.3g %.3g %.3g)", d[0], d[1], d[2]));
        }
        if (!green.empty()) {
            const auto px = meanPixel(green), d = meanData(green);
            report(px[1] > 1.1 * px[0] && px[1] > 1.1 * px[2], fmt("green wall green-dominant on screen (mean RGB %.0f %.0f %.0f)", px[0], px[1], px[2]));
            report(d[1] > d[0] && d[1] > d[2], fmt("green wall green-dominant in the export (B = %.3g %.3g %.3g)", d[0], d[1], d[2]));
        }
        // The blocks' footprints (x, z extents of their elements) and the floor around them.
        struct Box {
            double x0 = 1e9, x1 = -1e9, z0 = 1e9, z1 = -1e9;
        };
        std::vector<Box> blocks;
        for (const char* name : {"short_block", "tall_block"}) {
            Box b;
            for (const auto& [id, r] : rows)
                if (r.surface == name) {
                    b.x0 = std::min(b.x0, r.cx);
                    b.x1 = std::max(b.x1, r.cx);
                    b.z0 = std::min(b.z0, r.cz);
                    b.z1 = std::max(b.z1, r.cz);
                }
            if (b.x0 <= b.x1) blocks.push_back(b);
        }
        auto distance = [&](const ElementRow& r) {
            double best = 1e9;
            for (const Box& b : blocks) {
                const double dx = std::max({b.x0 - r.cx, 0.0, r.cx - b.x1}), dz = std::max({b.z0 - r.cz, 0.0, r.cz - b.z1});
                best = std::min(best, std::hypot(dx, dz));
            }
            return best;
        };
        // Visible floor elements ordered by distance to the nearest block: the closest third
        // lie in the blocks' shadows, the farthest third on the open floor.
        std::vector<std::pair<double, Probe>> floor;
        for (const Probe& p : by_surface["floor"]) floor.push_back({distance(rows[p.id]), p});
        std::sort(floor.begin(), floor.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
        std::vector<Probe> near, open;
        for (std::size_t k = 0; k < floor.size(); ++k) {
            if (3 * k < floor.size()) near.push_back(floor[k].second);
            else if (3 * k >= 2 * floor.size()) open.push_back(floor[k].second);
        }
        report(near.size() >= 2 && open.size() >= 2,
               fmt("floor probed beside the blocks (%.0f elements) and in the open (%.0f)", double(near.size()), double(open.size())));
        if (near.size() >= 2 && open.size() >= 2) {
            const double pn = luminance(meanPixel(near)), po = luminance(meanPixel(open));
            const double dn = luminance(meanData(near)), dopen = luminance(meanData(open));
            report(dn < 0.9 * dopen, fmt("floor in the blocks' shadows darker in the export (B lum %.3g vs open %.3g)", dn, dopen));
            report(pn < 0.95 * po, fmt("floor in the blocks' shadows darker on screen (lum %.1f vs open %.1f)", pn, po));
        }
        // The screen follows the data: luminances of all probed non-emitters correlate.
        const auto& display = state["display"];
        const double exposure = display["exposure"].get<double>(), gamma = display["gamma"].get<double>();
        const bool clamp = display["tone_map"].get<std::string>() == "clamp";
        std::vector<double> xs, ys;
        for (const auto& [surface, probes] : by_surface)
            for (const Probe& p : probes) {
                if (surface == "light") continue;
                std::array<double, 3> expected{};
                for (int k = 0; k < 3; ++k) {
                    double v = std::max(0.0, rows[p.id].b[std::size_t(k)] * exposure);
                    v = clamp ? std::min(v, 1.0) : v / (1 + v);
                    expected[std::size_t(k)] = 255 * std::pow(v, 1 / gamma);
                }
                xs.push_back(luminance(expected));
                ys.push_back(luminance(p.pixel));
            }
        double mx = 0, my = 0;
        for (std::size_t k = 0; k < xs.size(); ++k) mx += xs[k] / xs.size(), my += ys[k] / ys.size();
        double sxy = 0, sxx = 0, syy = 0;
        for (std::size_t k = 0; k < xs.size(); ++k)
            sxy += (xs[k] - mx) * (ys[k] - my), sxx += (xs[k] - mx) * (xs[k] - mx), syy += (ys[k] - my) * (ys[k] - my);
        const double r = sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0;
        report(xs.size() >= 20 && r > 0.9, fmt("screen luminance follows the exported radiosity (r = %.3f over %.0f elements)", r, double(xs.size())));
    }
    std::printf("%s\n", failures ? "FAILED" : "all checks passed");
    return failures ? 1 : 0;
}
