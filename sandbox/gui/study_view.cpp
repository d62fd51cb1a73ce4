// The study plot (study_view.h): study.csv read, the Pareto front found, log-log axes drawn.
#include "study_view.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "convergence_view.h"
#include "core/errors.h"
#include "io/output.h"

namespace fs = std::filesystem;

namespace sandbox {

namespace {

double number(const std::map<std::string, std::string>& row, const char* column) {
    auto it = row.find(column);
    if (it == row.end() || it->second.empty()) return std::nan("");
    char* end = nullptr;
    const double v = std::strtod(it->second.c_str(), &end);
    return end && *end == '\0' ? v : std::nan("");
}

std::string text(const std::map<std::string, std::string>& row, const char* column) {
    auto it = row.find(column);
    return it == row.end() ? std::string() : it->second;
}

ImU32 rgb(const std::array<unsigned char, 3>& c, int alpha = 255) { return IM_COL32(c[0], c[1], c[2], alpha); }

// "0.01", "1", "30": a tick label of a log axis.
std::string tickLabel(double v, const char* suffix) {
    char out[32];
    std::snprintf(out, sizeof out, "%g%s", v, suffix);
    return out;
}

// Ticks of a log axis over [lo, hi] (log10 units): every decade, and 2 and 5 when it spans few.
std::vector<double> logTicks(double lo, double hi) {
    std::vector<double> out;
    const bool fine = hi - lo < 2.5;
    for (int d = int(std::floor(lo)); d <= int(std::ceil(hi)); ++d)
        for (double m : {1.0, 2.0, 5.0}) {
            if (m != 1.0 && !fine) continue;
            const double t = std::log10(m) + d;
            if (t >= lo - 1e-9 && t <= hi + 1e-9) out.push_back(t);
        }
    return out;
}

void dashedLine(ImDrawList* dl, ImVec2 a, ImVec2 b, ImU32 colour, float thickness, float dash) {
    const float length = std::hypot(b.x - a.x, b.y - a.y);
    if (length <= 0) return;
    const ImVec2 step((b.x - a.x) / length, (b.y - a.y) / length);
    for (float t = 0; t < length; t += 2 * dash) {
        const float e = std::min(length, t + dash);
        dl->AddLine(ImVec2(a.x + step.x * t, a.y + step.y * t), ImVec2(a.x + step.x * e, a.y + step.y * e), colour,
                    thickness);
    }
}

}  // namespace

void StudyPlot::load(const std::string& folder) {
    fs::path csv = folder;
    std::error_code error;
    if (fs::is_directory(csv, error)) csv /= "study.csv";
    if (!fs::is_regular_file(csv, error))
        throw rad::UserError(csv.string() + ": no study here (make one with `radiosity study ... --out " + folder +
                             "`)");
    const auto rows = rad::readCsvRows(csv);
    if (rows.empty()) throw rad::UserError(csv.string() + ": holds no run");
    for (const char* column : {"status", "method", "wall_s", "surface_max"})
        if (!rows.front().count(column))
            throw rad::UserError(csv.string() + ": not a study.csv of `radiosity study` (no column '" + column + "')");
    std::vector<StudyRun> runs;
    std::vector<std::string> methods;
    std::vector<std::size_t> method_index;
    double noise = 0;
    for (const auto& row : rows) {
        StudyRun r;
        r.status = text(row, "status");
        r.method = text(row, "method");
        r.mesher = text(row, "mesher");
        r.form_factors = text(row, "form_factors");
        r.solver = text(row, "solver");
        r.seed = text(row, "seed");
        r.worst_surface = text(row, "worst_surface");
        r.message = text(row, "message");
        const double elements = number(row, "elements");
        r.elements = std::isfinite(elements) ? long(elements) : 0;
        r.wall_s = number(row, "wall_s");
        r.surface_max = number(row, "surface_max");
        r.probe_l1 = number(row, "probe_l1");
        r.noise_surface_max = number(row, "noise_surface_max");
        r.plotted = r.status == "ok" && r.wall_s > 0 && r.surface_max > 0;  // false for NaN too
        if (std::isfinite(r.noise_surface_max)) noise = std::max(noise, r.noise_surface_max);
        auto m = std::find(methods.begin(), methods.end(), r.method);
        method_index.push_back(std::size_t(m - methods.begin()));
        if (m == methods.end()) methods.push_back(r.method);
        runs.push_back(std::move(r));
    }
    // The Pareto front: fastest first, each run more accurate than every faster one.
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < runs.size(); ++i)
        if (runs[i].plotted) order.push_back(i);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return runs[a].wall_s < runs[b].wall_s || (runs[a].wall_s == runs[b].wall_s && runs[a].surface_max < runs[b].surface_max);
    });
    std::vector<std::size_t> front;
    double best = INFINITY;
    for (std::size_t i : order)
        if (runs[i].surface_max < best) {
            best = runs[i].surface_max;
            front.push_back(i);
        }
    folder_ = folder;
    runs_ = std::move(runs);
    methods_ = std::move(methods);
    method_index_ = std::move(method_index);
    front_ = std::move(front);
    noise_level_ = 2.0 * noise;
}

long StudyPlot::draw(ImVec2 size, long loaded_run) {
    drawn_.clear();
    const float font = ImGui::GetFontSize();
    size.x = std::max(size.x, 8 * font);
    size.y = std::max(size.y, 6 * font);
    const ImVec2 p0 = ImGui::GetCursorScreenPos();
    ImGui::InvisibleButton("study plot", size);
    const bool hovered = ImGui::IsItemHovered();
    const bool clicked = ImGui::IsItemClicked(ImGuiMouseButton_Left);
    const ImVec2 p1(p0.x + size.x, p0.y + size.y);
    rect_ = {p0.x, p0.y, p1.x, p1.y};
    ImDrawList* dl = ImGui::GetWindowDrawList();
    dl->PushClipRect(p0, p1, true);
    const ImU32 ink = IM_COL32(30, 30, 30, 255), grid = IM_COL32(222, 222, 222, 255);
    dl->AddRectFilled(p0, p1, IM_COL32(242, 242, 242, 255));

    // Ranges (log10 units) over the plotted runs and the noise line, padded a little.
    double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
    for (const StudyRun& r : runs_) {
        if (!r.plotted) continue;
        x_lo = std::min(x_lo, std::log10(r.wall_s));
        x_hi = std::max(x_hi, std::log10(r.wall_s));
        y_lo = std::min(y_lo, std::log10(r.surface_max));
        y_hi = std::max(y_hi, std::log10(r.surface_max));
    }
    if (!std::isfinite(x_lo)) {
        dl->AddText(ImVec2(p0.x + font, p0.y + font), ink, "no run of this study has a time and an error to plot");
        dl->PopClipRect();
        return -1;
    }
    if (noise_level_ > 0) {
        y_lo = std::min(y_lo, std::log10(noise_level_));
        y_hi = std::max(y_hi, std::log10(noise_level_));
    }
    auto pad = [](double& lo, double& hi) {
        const double span = std::max(hi - lo, 0.6);
        const double mid = 0.5 * (lo + hi);
        lo = mid - 0.58 * span;
        hi = mid + 0.58 * span;
    };
    pad(x_lo, x_hi);
    pad(y_lo, y_hi);

    // The plot area: room for the tick labels left and below, the axis titles above and below.
    const float left = ImGui::CalcTextSize("0.05%").x + 0.9f * font, bottom = 2.7f * font, top = 1.7f * font;
    const ImVec2 a0(p0.x + left, p0.y + top), a1(p1.x - 0.9f * font, p1.y - bottom);
    if (a1.x - a0.x < 4 * font || a1.y - a0.y < 3 * font) {
        dl->PopClipRect();
        return -1;
    }
    auto sx = [&](double log_v) { return float(a0.x + (log_v - x_lo) / (x_hi - x_lo) * (a1.x - a0.x)); };
    auto sy = [&](double log_v) { return float(a1.y - (log_v - y_lo) / (y_hi - y_lo) * (a1.y - a0.y)); };
    dl->AddRectFilled(a0, a1, IM_COL32(255, 255, 255, 255));
    for (double t : logTicks(x_lo, x_hi)) {
        const float x = sx(t);
        dl->AddLine(ImVec2(x, a0.y), ImVec2(x, a1.y), grid);
        const std::string label = tickLabel(std::pow(10.0, t), "");
        dl->AddText(ImVec2(x - 0.5f * ImGui::CalcTextSize(label.c_str()).x, a1.y + 0.2f * font), ink, label.c_str());
    }
    for (double t : logTicks(y_lo, y_hi)) {
        const float y = sy(t);
        dl->AddLine(ImVec2(a0.x, y), ImVec2(a1.x, y), grid);
        const std::string label = tickLabel(100.0 * std::pow(10.0, t), "%");
        const ImVec2 extent = ImGui::CalcTextSize(label.c_str());
        dl->AddText(ImVec2(a0.x - extent.x - 0.3f * font, y - 0.5f * extent.y), ink, label.c_str());
    }
    dl->AddRect(a0, a1, IM_COL32(120, 120, 120, 255));
    const char* x_title = "wall time of the whole run (s, log)";
    dl->AddText(ImVec2(0.5f * (a0.x + a1.x - ImGui::CalcTextSize(x_title).x), a1.y + 1.35f * font), ink, x_title);
    dl->AddText(ImVec2(p0.x + 0.3f * font, p0.y + 0.3f * font), ink,
                "worst surface error against the reference (log)");

    if (noise_level_ > 0) {
        const float y = sy(std::log10(noise_level_));
        dashedLine(dl, ImVec2(a0.x, y), ImVec2(a1.x, y), IM_COL32(110, 110, 110, 255), 1.5f, 0.35f * font);
        const char* label = "2x reference noise";  // at the left: the legend is at the right
        dl->AddText(ImVec2(a0.x + 0.3f * font, y - 1.1f * font), IM_COL32(90, 90, 90, 255), label);
    }
    // The front, fastest to most accurate.
    for (std::size_t k = 1; k < front_.size(); ++k) {
        const StudyRun& a = runs_[front_[k - 1]];
        const StudyRun& b = runs_[front_[k]];
        dl->AddLine(ImVec2(sx(std::log10(a.wall_s)), sy(std::log10(a.surface_max))),
                    ImVec2(sx(std::log10(b.wall_s)), sy(std::log10(b.surface_max))), IM_COL32(60, 60, 60, 255),
                    2.0f);
    }
    // The runs; the one under the mouse is found on the way.
    const float radius = std::max(4.0f, 0.38f * font);
    const ImVec2 mouse = ImGui::GetIO().MousePos;
    long hover = -1;
    float hover_d = 1.6f * radius + 4;
    for (std::size_t i = 0; i < runs_.size(); ++i) {
        const StudyRun& r = runs_[i];
        if (!r.plotted) continue;
        const ImVec2 c(sx(std::log10(r.wall_s)), sy(std::log10(r.surface_max)));
        const auto colour = chartColour(method_index_[i]);
        dl->AddCircleFilled(c, radius, rgb(colour));
        if (std::find(front_.begin(), front_.end(), i) != front_.end())
            dl->AddCircle(c, radius + 1.0f, IM_COL32(40, 40, 40, 255), 0, 1.5f);
        if (long(i) == loaded_run) dl->AddCircle(c, radius + 4.0f, IM_COL32(0, 0, 0, 255), 0, 2.5f);
        drawn_.push_back({i, c.x, c.y, colour});
        const float d = std::hypot(mouse.x - c.x, mouse.y - c.y);
        if (hovered && d < hover_d) hover_d = d, hover = long(i);
    }
    // Legend, top right (slow and inaccurate: the corner no good run is in).
    float legend_w = 0;
    for (const std::string& m : methods_) legend_w = std::max(legend_w, ImGui::CalcTextSize(m.c_str()).x);
    legend_w += 2.2f * font;
    const float line = 1.15f * font;
    const ImVec2 l0(a1.x - legend_w - 0.4f * font, a0.y + 0.4f * font);
    const ImVec2 l1(a1.x - 0.4f * font, l0.y + line * float(methods_.size() + 1) + 0.4f * font);
    dl->AddRectFilled(l0, l1, IM_COL32(255, 255, 255, 225));
    dl->AddRect(l0, l1, IM_COL32(170, 170, 170, 255));
    for (std::size_t m = 0; m < methods_.size(); ++m) {
        const float y = l0.y + 0.2f * font + line * float(m);
        dl->AddCircleFilled(ImVec2(l0.x + 0.8f * font, y + 0.5f * line), radius, rgb(chartColour(m)));
        dl->AddText(ImVec2(l0.x + 1.6f * font, y), ink, methods_[m].c_str());
    }
    const float y = l0.y + 0.2f * font + line * float(methods_.size());
    dl->AddLine(ImVec2(l0.x + 0.3f * font, y + 0.5f * line), ImVec2(l0.x + 1.3f * font, y + 0.5f * line),
                IM_COL32(60, 60, 60, 255), 2.0f);
    dl->AddText(ImVec2(l0.x + 1.6f * font, y), ink, "Pareto front");
    dl->PopClipRect();

    if (hover >= 0) {
        const StudyRun& r = runs_[std::size_t(hover)];
        const ImVec2 c(sx(std::log10(r.wall_s)), sy(std::log10(r.surface_max)));
        dl->AddCircle(c, radius + 3.0f, IM_COL32(255, 170, 0, 255), 0, 2.5f);
        ImGui::BeginTooltip();
        ImGui::TextUnformatted(r.method.c_str());
        ImGui::Text("mesher        %s", r.mesher.c_str());
        ImGui::Text("form factors  %s", r.form_factors.c_str());
        ImGui::Text("solver        %s", r.solver.c_str());
        ImGui::Text("seed %s, %ld elements", r.seed.c_str(), r.elements);
        ImGui::Text("wall time %.3g s, worst surface error %.3g%% (%s), mean probe error %.3g%%", r.wall_s,
                    100 * r.surface_max, r.worst_surface.c_str(), 100 * r.probe_l1);
        if (std::find(front_.begin(), front_.end(), std::size_t(hover)) != front_.end())
            ImGui::TextUnformatted("on the Pareto front: no run is both faster and more accurate");
        ImGui::TextDisabled("click: load this configuration into pipeline A and run it");
        ImGui::EndTooltip();
    }
    return clicked ? hover : -1;
}

}  // namespace sandbox
