// sandbox-accuracy-check: the pixel and state checks of the sandbox's true-error gui test
// (run_gui_accuracy.sh). The views' own checks (rendered, not black) are
// sandbox-screenshot-check's; these are the accuracy features':
//
//   sandbox-accuracy-check SHOT.png SHOT.json [--expect-study-run N --expect-mesher PREFIX]
//   sandbox-accuracy-check SHOT.png SHOT.json --print-study-point N
//
//   * the scene's reference was found and used, and the state JSON has the error of the shown
//     snapshot (worst surface, mean probe, the reference's noise) and an error curve of more
//     than one point;
//   * the convergence chart draws the error curve: enough of its pixels are the error curve's
//     colour (the state says which, the run's colour darkened);
//   * the scene view is coloured by the error: the colouring is "error vs reference", and
//     enough pixels of the view (left of its scalar bar) are the lookup table's saturated
//     colours, not only the grey of the elements without a probe;
//   * the study plot is shown and every run it plots is drawn at its point in its method's colour;
//   * with --expect-study-run N: run N of the study was clicked and loaded into pipeline A, whose
//     mesher spec begins with PREFIX, and which solved again.
// --print-study-point N prints "X Y", the window pixel of run N's point, and checks nothing (the
// test clicks there).
// Prints one line per check; exit 0 when all pass, 1 otherwise, 2 for unreadable input.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <stb_image.h>

namespace {

struct Picture {
    int w = 0, h = 0;
    std::vector<unsigned char> rgb;
    std::array<int, 3> at(int x, int y) const {
        x = std::clamp(x, 0, w - 1);
        y = std::clamp(y, 0, h - 1);
        const unsigned char* p = rgb.data() + (std::size_t(y) * std::size_t(w) + std::size_t(x)) * 3;
        return {p[0], p[1], p[2]};
    }
};

int failures = 0;
void report(bool ok, const std::string& what) {
    std::printf("%s  %s\n", ok ? "PASS" : "FAIL", what.c_str());
    if (!ok) ++failures;
}

std::string fmt(const char* format, double a, double b = 0, double c = 0) {
    char text[256];
    std::snprintf(text, sizeof text, format, a, b, c);
    return text;
}

bool near(const std::array<int, 3>& pixel, const nlohmann::json& colour, int tolerance) {
    for (int k = 0; k < 3; ++k)
        if (std::abs(pixel[std::size_t(k)] - colour[std::size_t(k)].get<int>()) > tolerance) return false;
    return true;
}

bool positiveNumber(const nlohmann::json& j, const char* key) {
    return j.contains(key) && j[key].is_number() && std::isfinite(j[key].get<double>()) && j[key].get<double>() > 0;
}

}  // namespace

int main(int argc, char** argv) {
    long expect_run = -1, print_run = -1;
    std::string expect_mesher;
    for (int i = 3; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--expect-study-run") expect_run = std::atol(argv[i + 1]);
        else if (a == "--expect-mesher") expect_mesher = argv[i + 1];
        else if (a == "--print-study-point") print_run = std::atol(argv[i + 1]);
        else argc = 0;  // unknown: usage
    }
    if (argc < 3 || argc % 2 == 0) {
        std::fprintf(stderr, "usage: sandbox-accuracy-check SHOT.png SHOT.json [--expect-study-run N --expect-mesher "
                             "PREFIX] [--print-study-point N]\n");
        return 2;
    }
    Picture pic;
    int channels = 0;
    unsigned char* data = stbi_load(argv[1], &pic.w, &pic.h, &channels, 3);
    if (!data) {
        std::fprintf(stderr, "sandbox-accuracy-check: %s: cannot read the PNG\n", argv[1]);
        return 2;
    }
    pic.rgb.assign(data, data + std::size_t(pic.w) * std::size_t(pic.h) * 3);
    stbi_image_free(data);
    nlohmann::json state;
    try {
        std::ifstream in(argv[2]);
        state = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "sandbox-accuracy-check: %s: %s\n", argv[2], e.what());
        return 2;
    }
    const nlohmann::json& views = state["views"];
    if (print_run >= 0) {
        if (state.contains("study"))
            for (const auto& p : state["study"]["points"])
                if (p["run"].get<long>() == print_run) {
                    std::printf("%.0f %.0f\n", p["x"].get<double>(), p["y"].get<double>());
                    return 0;
                }
        std::fprintf(stderr, "sandbox-accuracy-check: %s: the study plot draws no run %ld\n", argv[2], print_run);
        return 1;
    }

    // The reference, and the error numbers of the shown snapshot.
    const nlohmann::json reference = state.value("reference", nlohmann::json::object());
    report(reference.value("usable", false), "the scene's reference is used (" + reference.value("status", std::string()) + ")");
    const nlohmann::json accuracy = state["pipelines"][0].value("accuracy", nlohmann::json::object());
    report(positiveNumber(accuracy, "surface_max") && positiveNumber(accuracy, "probe_smooth_l1"),
           "A's state has the error of the shown snapshot (" + accuracy.value("summary", std::string("none")) + ")");
    report(positiveNumber(accuracy, "noise_surface_max") && positiveNumber(accuracy, "noise_probe_l1"),
           "A's state has the reference's noise");
    report(accuracy.value("curve_points", 0) >= 2,
           fmt("A's error curve has %.0f points (snapshots measured), expected >= 2", accuracy.value("curve_points", 0)));

    // The error curve in the convergence chart, by its colour.
    const nlohmann::json chart = state.value("convergence_chart", nlohmann::json::object());
    report(chart.value("error_curves", 0) >= 1, fmt("the chart draws %.0f error curve(s)", chart.value("error_curves", 0)));
    if (views.contains("convergence") && chart.contains("error_colour")) {
        const auto& r = views["convergence"];
        long matching = 0;
        for (int y = int(r[1].get<double>()); y < int(r[3].get<double>()); ++y)
            for (int x = int(r[0].get<double>()); x < int(r[2].get<double>()); ++x)
                matching += near(pic.at(x, y), chart["error_colour"], 14);
        report(matching >= 60, fmt("convergence chart: %.0f pixels of the error curve's colour (%.0f %.0f ...), "
                                   "expected >= 60",
                                   double(matching), chart["error_colour"][0].get<double>(),
                                   chart["error_colour"][1].get<double>()));
    } else {
        report(false, "the convergence view is shown with an error colour");
    }

    // The scene view coloured by the error.
    report(state["display"].value("colouring", std::string()) == "error vs reference",
           "the scene view's colouring is 'error vs reference'");
    if (views.contains("scene")) {
        const auto& r = views["scene"];
        const int x0 = int(r[0].get<double>()), x1 = int(r[2].get<double>());
        const int y0 = int(r[1].get<double>()), y1 = int(r[3].get<double>());
        const int bar_x = x0 + int(0.78 * (x1 - x0));  // the scalar bar is right of this
        long saturated = 0, grey = 0, n = 0;
        for (int y = y0 + 2; y < y1 - 2; ++y)
            for (int x = x0 + 2; x < bar_x; ++x) {
                const auto c = pic.at(x, y);
                const int spread = std::max({c[0], c[1], c[2]}) - std::min({c[0], c[1], c[2]});
                saturated += spread >= 100;
                grey += spread <= 6 && c[0] >= 120 && c[0] <= 160;  // the no-probe grey (0.55)
                ++n;
            }
        report(n > 0 && saturated > n / 100,
               fmt("scene view: %.1f%% of pixels in the error scale's colours, expected > 1%%", 100.0 * saturated / std::max(1L, n)));
        report(grey > 0, fmt("scene view: %.1f%% of pixels in the grey of elements without a probe", 100.0 * grey / std::max(1L, n)));
    } else {
        report(false, "the scene view is shown");
    }

    // The study plot.
    const nlohmann::json study = state.value("study", nlohmann::json::object());
    report(views.contains("study") && study.value("shown", false), "the study plot is shown");
    const long plotted = study.value("plotted", 0L);
    const nlohmann::json points = study.value("points", nlohmann::json::array());
    report(plotted >= 1 && long(points.size()) == plotted,
           fmt("the study plot draws %.0f points for %.0f plotted runs", double(points.size()), double(plotted)));
    for (const auto& p : points) {
        // The disc's middle (3 x 3) is the method's colour (the hover ring and outlines are outside).
        long hits = 0;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
                hits += near(pic.at(int(std::lround(p["x"].get<double>())) + dx, int(std::lround(p["y"].get<double>())) + dy),
                             p["colour"], 24);
        report(hits >= 5, fmt("study run %.0f is drawn at (%.0f, %.0f) in its method's colour", p["run"].get<double>(),
                              p["x"].get<double>(), p["y"].get<double>()));
    }
    if (expect_run >= 0) {
        const std::string mesher = state["pipelines"][0].value("mesher", std::string());
        report(study.value("loaded_run", -1L) == expect_run,
               fmt("study run %.0f was loaded into pipeline A (loaded: %.0f)", double(expect_run),
                   double(study.value("loaded_run", -1L))));
        report(mesher.rfind(expect_mesher, 0) == 0, "A's mesher is " + mesher + ", expected " + expect_mesher + "...");
        report(state["pipelines"][0].value("solves", 0L) >= 2,
               fmt("A solved %.0f times, expected >= 2 (the study's configuration ran)",
                   double(state["pipelines"][0].value("solves", 0L))));
    }
    return failures == 0 ? 0 : 1;
}
