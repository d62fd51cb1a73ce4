// Charts and images to PNG (chart.h), drawn on the software canvas (canvas.h).
//
// Layout, from the outside in: a title band at the top; below the plot the x tick labels and
// the x label; left of it the y label (rotated) and the y tick labels; right of it the guides'
// labels. The margins are measured from the labels themselves, so nothing overlaps and the
// plot takes the rest. Axis ranges are the data's (and the guides') with 5% padding on each
// side, in log10 on a log axis. Ticks: decades on a log axis (with minor ticks at 2..9, or
// every 2nd, 3rd... decade when there are many); when the range holds less than two decades,
// 1-2-5 mantissas (or 1..9, or linear 1-2-5 steps on a very narrow range). On a linear axis,
// 1-2-5 steps. The tick count starts from the axis length and drops until the labels stand
// apart. The legend goes in a plot corner where it hides no point, else beside or below the plot.
#include "figures/chart.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "core/errors.h"
#include "figures/canvas.h"

// The PNG encoder, private to this file.
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>

namespace rad::fig {

namespace {

// Sizes in pixels for a 1280 x 800 chart read on a projector.
constexpr double kTitleSize = 26, kLabelSize = 22, kTickSize = 18, kLegendSize = 18, kGuideSize = 17;
constexpr double kTickLength = 7, kMinorTickLength = 4, kMarkerSize = 11;

constexpr Colour kWhite{255, 255, 255}, kText{25, 25, 25}, kAxis{60, 60, 60};
constexpr Colour kGrid{218, 218, 218}, kMinorGrid{238, 238, 238};
constexpr Colour kGuide{125, 125, 125}, kGuideText{80, 80, 80}, kNoData{130, 130, 130};

double lineHeight(double size) { return fontAscent(size) + fontDescent(size); }

bool usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0); }

// The largest font size up to `size` at which `text` is at most `width` pixels wide.
double fittingSize(const std::string& text, double size, double width) {
    const double natural = textWidth(text, size);
    return natural <= width || natural <= 0 ? size : std::max(10.0, size * width / natural);
}

// ---- Numbers on the axes ----------------------------------------------------------------

std::string trimZeros(std::string s) {
    if (s.find('.') == std::string::npos)
        return s;
    while (s.back() == '0')
        s.pop_back();
    if (s.back() == '.')
        s.pop_back();
    return s;
}

// `significant` digits at most, trailing zeros dropped: 0.002, 0.5, 20, 10000; outside
// [0.001, 100000) as mantissa and exponent: 1e-4, 2.5e6.
std::string formatNumber(double v, int significant) {
    if (v == 0)
        return "0";
    const double a = std::abs(v);
    char buffer[64];
    int exponent = static_cast<int>(std::floor(std::log10(a)));
    if (a >= 1e-3 && a < 1e5) {
        std::snprintf(buffer, sizeof buffer, "%.*f", std::max(0, significant - 1 - exponent), v);
        return trimZeros(buffer);
    }
    double mantissa = v / std::pow(10.0, exponent);
    const double unit = std::pow(10.0, significant - 1);
    mantissa = std::round(mantissa * unit) / unit;
    if (std::abs(mantissa) >= 10)
        mantissa /= 10, exponent += 1;
    std::snprintf(buffer, sizeof buffer, "%.*f", significant - 1, mantissa);
    return trimZeros(buffer) + "e" + std::to_string(exponent);
}

struct Tick {
    double value;
    std::string label;  // empty for a minor tick
    bool major;
};

// 1, 2 or 5 times a power of ten: the nearest at or above `raw`.
double niceStep(double raw) {
    const double power = std::pow(10.0, std::floor(std::log10(raw)));
    const double f = raw / power;
    return (f <= 1.0 + 1e-9 ? 1.0 : f <= 2.0 + 1e-9 ? 2.0 : f <= 5.0 + 1e-9 ? 5.0 : 10.0) * power;
}

// About `target` ticks at multiples of a 1-2-5 step, labelled with the step's decimals.
std::vector<Tick> linearTicks(double lo, double hi, int target) {
    const double step = niceStep((hi - lo) / std::max(target, 1));
    const double largest = std::max(std::abs(lo), std::abs(hi));
    const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
    const bool scientific = largest >= 1e6 || step < 1e-4;
    std::vector<Tick> ticks;
    for (double k = std::ceil(lo / step - 1e-9); k <= std::floor(hi / step + 1e-9); k += 1) {
        const double v = k == 0 ? 0.0 : k * step;  // no "-0"
        char buffer[64];
        std::string label;
        if (scientific) {
            const double digits = v == 0 ? 0 : std::floor(std::log10(std::abs(v))) - std::floor(std::log10(step) + 1e-9);
            label = formatNumber(v, std::clamp(static_cast<int>(digits) + 1, 1, 15));
        } else {
            std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
            label = buffer;
        }
        ticks.push_back({v, label, true});
    }
    return ticks;
}

// Log-axis ticks for [lo, hi] (lo > 0) with at most `max_labels` labels.
std::vector<Tick> logTicks(double lo, double hi, int max_labels) {
    const double a = std::log10(lo), b = std::log10(hi);
    std::vector<Tick> ticks;
    const auto inside = [&](double v) { return v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9); };
    const int d0 = static_cast<int>(std::ceil(a - 1e-9)), d1 = static_cast<int>(std::floor(b + 1e-9));
    const int decades = d1 - d0 + 1;
    if (decades >= 2) {
        // Labelled decades every `every` decades; minor ticks at 2..9 when every decade is
        // labelled, else at the unlabelled decades.
        const int every = std::max(1, (decades + max_labels - 1) / std::max(max_labels, 1));
        for (int k = d0; k <= d1; ++k) {
            const double v = std::pow(10.0, k);
            const bool labelled = ((k % every) + every) % every == 0;
            ticks.push_back({v, labelled ? formatNumber(v, 1) : std::string(), labelled});
        }
        if (every == 1)
            for (int k = d0 - 1; k <= d1; ++k)
                for (int m = 2; m <= 9; ++m)
                    if (const double v = m * std::pow(10.0, k); inside(v))
                        ticks.push_back({v, "", false});
        return ticks;
    }
    // Less than two decades: label 1-2-5 mantissas (at least 3 of them), or every mantissa 1..9
    // (at least 4), with the others minor; else 1-2-5 steps as on a linear axis.
    const std::vector<std::vector<int>> choices = {{1, 2, 5}, {1, 2, 3, 4, 5, 6, 7, 8, 9}};
    for (const std::vector<int>& mantissas : choices) {
        const int enough = mantissas.size() == 3 ? 3 : 4;
        std::vector<Tick> candidate;
        int labelled = 0;
        for (int k = static_cast<int>(std::floor(a)); k <= static_cast<int>(std::ceil(b)); ++k)
            for (int m = 1; m <= 9; ++m) {
                const double v = m * std::pow(10.0, k);
                if (!inside(v))
                    continue;
                const bool major = std::find(mantissas.begin(), mantissas.end(), m) != mantissas.end();
                candidate.push_back({v, major ? formatNumber(v, 2) : std::string(), major});
                labelled += major;
            }
        if (labelled >= enough && labelled <= std::max(max_labels, enough))
            return candidate;
    }
    return linearTicks(lo, hi, max_labels);
}

// ---- Layout -------------------------------------------------------------------------------

struct Range {
    double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
    void add(double v) { lo = std::min(lo, v), hi = std::max(hi, v); }
    bool empty() const { return lo > hi; }
};

// The range with 5% padding on each side (in log10 on a log axis); a single value gets room
// around it.
void padRange(const Range& r, bool log, double& lo, double& hi) {
    if (log) {
        double a = std::log10(r.lo), b = std::log10(r.hi);
        const double pad = b - a > 1e-12 ? 0.05 * (b - a) : 0.5;
        lo = std::pow(10.0, a - pad), hi = std::pow(10.0, b + pad);
        return;
    }
    const double span = r.hi - r.lo;
    const double pad = span > 1e-300 ? 0.05 * span : (r.lo != 0 ? 0.1 * std::abs(r.lo) : 1.0);
    lo = r.lo - pad, hi = r.hi + pad;
}

// One axis of the layout: maps data to pixels from p0 (at lo) to p1 (at hi).
struct Axis {
    double lo, hi;
    bool log;
    double p0, p1;
    double toPixel(double v) const {
        const double t0 = log ? std::log10(lo) : lo, t1 = log ? std::log10(hi) : hi;
        const double t = log ? std::log10(v) : v;
        return p0 + (t - t0) / (t1 - t0) * (p1 - p0);
    }
};

// Ticks whose labels stand apart along the axis: from `target` labels down.
std::vector<Tick> fittingTicks(const Axis& axis, bool horizontal, int target) {
    std::vector<Tick> ticks;
    for (int n = std::max(target, 2); n >= 2; --n) {
        ticks = axis.log ? logTicks(axis.lo, axis.hi, n) : linearTicks(axis.lo, axis.hi, n);
        std::vector<std::pair<double, double>> extents;  // along the axis, sorted
        for (const Tick& t : ticks)
            if (t.major) {
                const double p = axis.toPixel(t.value);
                const double half = horizontal ? textWidth(t.label, kTickSize) / 2 : lineHeight(kTickSize) / 2;
                extents.push_back({std::min(p - half, p + half), std::max(p - half, p + half)});
            }
        std::sort(extents.begin(), extents.end());
        const double gap = horizontal ? 14.0 : 8.0;
        bool apart = true;
        for (std::size_t i = 1; i < extents.size(); ++i)
            apart = apart && extents[i].first - extents[i - 1].second >= gap;
        if (apart)
            break;
    }
    return ticks;
}

// Everything the drawing needs to know about where things go.
struct Frame {
    ChartLayout layout;
    Axis x, y;
    std::vector<Tick> x_ticks, y_ticks;
    double title_size = kTitleSize, x_label_size = kLabelSize, y_label_size = kLabelSize;
    double title_y = 0;  // top of the title's line
};

double snap(double p) { return std::floor(p) + 0.5; }  // to a pixel centre (crisp 1-pixel lines)

// legend_room, legend_below: pixels kept free at the right of the image, or at its bottom, for
// a legend outside the plot.
Frame frameChart(const Chart& chart, double legend_room = 0, double legend_below = 0) {
    if (chart.width < 160 || chart.height < 120)
        throw std::invalid_argument("chart size " + std::to_string(chart.width) + " x " + std::to_string(chart.height) +
                                    " is below 160 x 120 pixels");
    Frame f;
    ChartLayout& L = f.layout;
    L.log_x = chart.log_x, L.log_y = chart.log_y;

    Range xr, yr;
    for (const Series& s : chart.series)
        for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
            if (usable(s.x[i], L.log_x) && usable(s.y[i], L.log_y))
                xr.add(s.x[i]), yr.add(s.y[i]);
    L.has_data = !xr.empty();
    for (const Chart::Guide& g : chart.guides)
        if (usable(g.y, L.log_y))
            yr.add(g.y);
    if (L.has_data)
        padRange(xr, L.log_x, L.x_min, L.x_max);
    else
        L.x_min = L.log_x ? 1.0 : 0.0, L.x_max = L.log_x ? 10.0 : 1.0;
    if (!yr.empty())
        padRange(yr, L.log_y, L.y_min, L.y_max);
    else
        L.y_min = L.log_y ? 1.0 : 0.0, L.y_max = L.log_y ? 10.0 : 1.0;

    const double W = chart.width, H = chart.height;
    f.title_size = fittingSize(chart.title, kTitleSize, W - 40);
    f.x_label_size = fittingSize(chart.x_label, kLabelSize, W - 200);
    f.y_label_size = fittingSize(chart.y_label, kLabelSize, H - 200);

    // Top and bottom first: they fix the plot's height, which sets the y ticks.
    f.title_y = 16;
    const double top = chart.title.empty() ? 24 : f.title_y + lineHeight(f.title_size) + 22;
    const double tick_labels = kTickLength + 6 + lineHeight(kTickSize);
    const double bottom =
        tick_labels + (chart.x_label.empty() ? 16 : 12 + lineHeight(f.x_label_size) + 14) + legend_below;
    L.plot_top = snap(top);
    L.plot_bottom = snap(H - bottom);
    f.y = {L.y_min, L.y_max, L.log_y, L.plot_bottom, L.plot_top};
    f.y_ticks = fittingTicks(f.y, false, std::clamp(static_cast<int>((L.plot_bottom - L.plot_top) / 55), 4, 14));

    // Left: the y label and the widest y tick label; right: the widest guide label.
    double widest = 0;
    for (const Tick& t : f.y_ticks)
        if (t.major)
            widest = std::max(widest, textWidth(t.label, kTickSize));
    const double left = 16 + (chart.y_label.empty() ? 0 : lineHeight(f.y_label_size) + 14) + widest + 8 + kTickLength;
    double right = 28 + legend_room;
    for (const Chart::Guide& g : chart.guides)
        if (usable(g.y, L.log_y))
            right = std::max(right, 10 + textWidth(g.label, kGuideSize) + 16 + legend_room);
    L.plot_left = snap(left);

    // The x ticks, then room for the last label to end inside the image.
    for (int pass = 0; pass < 2; ++pass) {
        L.plot_right = snap(W - right);
        f.x = {L.x_min, L.x_max, L.log_x, L.plot_left, L.plot_right};
        f.x_ticks = fittingTicks(f.x, true, std::clamp(static_cast<int>((L.plot_right - L.plot_left) / 100), 4, 14));
        double overhang = 0;
        for (const Tick& t : f.x_ticks)
            if (t.major)
                overhang = std::max(overhang, f.x.toPixel(t.value) + textWidth(t.label, kTickSize) / 2 - (W - 10));
        if (overhang <= 0)
            break;
        right += overhang;
    }
    return f;
}

// ---- Drawing ------------------------------------------------------------------------------

Marker markerOf(const Series& s, std::size_t index) {
    constexpr Marker cycle[] = {Marker::circle, Marker::square, Marker::triangle, Marker::diamond};
    return s.marker == Marker::automatic ? cycle[index % 4] : s.marker;
}

Stroke seriesStroke(const Series& s) {
    Stroke stroke{s.colour, s.line_width};
    if (s.dashed)
        stroke.dash = 6 * s.line_width, stroke.gap = 4 * s.line_width;  // round ends eat into the gap
    return stroke;
}

// The series' usable points in pixels, split where a point is unusable (the polyline breaks).
std::vector<std::vector<Point>> seriesRuns(const Series& s, const ChartLayout& L) {
    std::vector<std::vector<Point>> runs(1);
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
        if (usable(s.x[i], L.log_x) && usable(s.y[i], L.log_y))
            runs.back().push_back({L.toPixelX(s.x[i]), L.toPixelY(s.y[i])});
        else if (!runs.back().empty())
            runs.emplace_back();
    }
    return runs;
}

void drawAxes(Canvas& canvas, const Chart& chart, const Frame& f) {
    const ChartLayout& L = f.layout;
    const Rect plot{L.plot_left, L.plot_top, L.plot_right, L.plot_bottom};
    // Grid: minor lines first, so the major ones lie on top.
    for (int major = 0; major < 2; ++major) {
        const Stroke grid{major ? kGrid : kMinorGrid, 1.0};
        for (const Tick& t : f.x_ticks)
            if (t.major == (major == 1)) {
                const double x = snap(f.x.toPixel(t.value));
                canvas.drawLine({x, plot.y0}, {x, plot.y1}, grid);
            }
        for (const Tick& t : f.y_ticks)
            if (t.major == (major == 1)) {
                const double y = snap(f.y.toPixel(t.value));
                canvas.drawLine({plot.x0, y}, {plot.x1, y}, grid);
            }
    }
    // Ticks outside the frame, and their labels.
    const Stroke tick{kAxis, 1.0};
    const TextStyle x_labels{kTickSize, kText, Align::centre, VAlign::top};
    const TextStyle y_labels{kTickSize, kText, Align::right, VAlign::middle};
    for (const Tick& t : f.x_ticks) {
        const double x = snap(f.x.toPixel(t.value));
        canvas.drawLine({x, plot.y1}, {x, plot.y1 + (t.major ? kTickLength : kMinorTickLength)}, tick);
        if (t.major)
            canvas.drawText(t.label, {f.x.toPixel(t.value), plot.y1 + kTickLength + 5}, x_labels);
    }
    for (const Tick& t : f.y_ticks) {
        const double y = snap(f.y.toPixel(t.value));
        canvas.drawLine({plot.x0 - (t.major ? kTickLength : kMinorTickLength), y}, {plot.x0, y}, tick);
        if (t.major)
            canvas.drawText(t.label, {plot.x0 - kTickLength - 6, f.y.toPixel(t.value)}, y_labels);
    }
    // Title and axis labels.
    const double centre_x = (plot.x0 + plot.x1) / 2, centre_y = (plot.y0 + plot.y1) / 2;
    if (!chart.title.empty()) {
        // Over the plot, unless that would push it off the image.
        const double half = textWidth(chart.title, f.title_size) / 2;
        const double x = std::clamp(centre_x, half + 10, canvas.width() - half - 10);
        canvas.drawText(chart.title, {x, f.title_y}, {f.title_size, kText, Align::centre, VAlign::top});
    }
    if (!chart.x_label.empty())
        canvas.drawText(chart.x_label, {centre_x, plot.y1 + kTickLength + 6 + lineHeight(kTickSize) + 12},
                        {f.x_label_size, kText, Align::centre, VAlign::top});
    if (!chart.y_label.empty())
        canvas.drawText(chart.y_label, {16, centre_y}, {f.y_label_size, kText, Align::centre, VAlign::top, true});
}

void drawGuides(Canvas& canvas, const Chart& chart, const Frame& f) {
    const ChartLayout& L = f.layout;
    struct Label {
        double y;
        const std::string* text;
    };
    std::vector<Label> labels;
    canvas.setClip({L.plot_left, L.plot_top, L.plot_right, L.plot_bottom});
    for (const Chart::Guide& g : chart.guides) {
        if (!usable(g.y, L.log_y))
            continue;
        const double y = L.toPixelY(g.y);
        canvas.drawLine({L.plot_left, y}, {L.plot_right, y}, {kGuide, 1.5, 8.0, 5.0});
        if (!g.label.empty())
            labels.push_back({y, &g.label});
    }
    canvas.resetClip();
    // Labels right of the plot, moved apart where guides lie close together.
    std::sort(labels.begin(), labels.end(), [](const Label& a, const Label& b) { return a.y < b.y; });
    const double spacing = lineHeight(kGuideSize) + 2;
    for (std::size_t i = 1; i < labels.size(); ++i)
        labels[i].y = std::max(labels[i].y, labels[i - 1].y + spacing);
    for (std::size_t i = labels.size(); i-- > 0;) {
        const double limit = i + 1 < labels.size() ? labels[i + 1].y - spacing : L.plot_bottom;
        labels[i].y = std::min(labels[i].y, limit);
    }
    for (const Label& label : labels)
        canvas.drawText(*label.text, {L.plot_right + 10, label.y}, {kGuideSize, kGuideText, Align::left, VAlign::middle});
}

void drawSeries(Canvas& canvas, const Chart& chart, const ChartLayout& L) {
    canvas.setClip({L.plot_left + 0.5, L.plot_top + 0.5, L.plot_right - 0.5, L.plot_bottom - 0.5});
    for (std::size_t k = 0; k < chart.series.size(); ++k) {
        const Series& s = chart.series[k];
        const std::vector<std::vector<Point>> runs = seriesRuns(s, L);
        if (s.line)
            for (const std::vector<Point>& run : runs)
                canvas.drawPolyline(run, seriesStroke(s));
        if (s.markers)
            for (const std::vector<Point>& run : runs)
                for (const Point& p : run)
                    canvas.drawMarker(markerOf(s, k), p, kMarkerSize, s.colour, kWhite, 1.25);
    }
    canvas.resetClip();
}

// The legend's rows: the series with a label.
struct Legend {
    std::vector<std::size_t> entries;
    double row = 0, pad = 10, sample = 40, w = 0, h = 0;
    int columns = 1;       // entries row by row, `columns` to a row
    double column_w = 0;   // one column's width
};

Legend legendOf(const Chart& chart) {
    Legend g;
    double widest = 0;
    for (std::size_t k = 0; k < chart.series.size(); ++k)
        if (!chart.series[k].label.empty()) {
            g.entries.push_back(k);
            widest = std::max(widest, textWidth(chart.series[k].label, kLegendSize));
        }
    g.row = std::round(lineHeight(kLegendSize) + 8);
    g.column_w = g.w = std::round(g.pad + g.sample + 10 + widest + g.pad + 4);
    g.h = std::round(2 * g.pad + g.row * g.entries.size());
    return g;
}

// The corner of the plot whose legend box hides the fewest points (top right first), and what it
// hides there: markers count 4, every 4 pixels of line 1 (0: it hides nothing).
std::pair<Rect, double> legendCorner(const Chart& chart, const ChartLayout& L, const Legend& g) {
    std::vector<Point> markers, line_samples;
    for (const Series& s : chart.series)
        for (const std::vector<Point>& run : seriesRuns(s, L)) {
            if (s.markers)
                markers.insert(markers.end(), run.begin(), run.end());
            if (s.line)
                for (std::size_t i = 1; i < run.size(); ++i) {
                    const double length = std::hypot(run[i].x - run[i - 1].x, run[i].y - run[i - 1].y);
                    for (double t = 0; t < length; t += 4)
                        line_samples.push_back({run[i - 1].x + (run[i].x - run[i - 1].x) * t / length,
                                                run[i - 1].y + (run[i].y - run[i - 1].y) * t / length});
                }
        }
    const double inset = 12;
    const double x_left = L.plot_left + inset, x_right = L.plot_right - inset - g.w;
    const double y_top = L.plot_top + inset, y_bottom = L.plot_bottom - inset - g.h;
    const Point corners[] = {{x_right, y_top}, {x_left, y_top}, {x_right, y_bottom}, {x_left, y_bottom}};
    Rect box;
    double best = std::numeric_limits<double>::infinity();
    for (const Point& c : corners) {
        const Rect candidate{c.x, c.y, c.x + g.w, c.y + g.h};
        const Rect grown{candidate.x0 - 6, candidate.y0 - 6, candidate.x1 + 6, candidate.y1 + 6};
        double hidden = 0;
        for (const Point& p : markers)
            hidden += grown.contains(p) ? 4 : 0;
        for (const Point& p : line_samples)
            hidden += grown.contains(p) ? 1 : 0;
        if (hidden < best)
            best = hidden, box = candidate;
    }
    return {box, best};
}

void drawLegend(Canvas& canvas, const Chart& chart, const Legend& g, Rect box) {
    box = {std::round(box.x0), std::round(box.y0), std::round(box.x1), std::round(box.y1)};
    canvas.fillRect(box, kWhite, 0.88);
    canvas.strokeRect(box, {190, 190, 190}, 1.0);
    for (std::size_t i = 0; i < g.entries.size(); ++i) {
        const Series& s = chart.series[g.entries[i]];
        const std::size_t column = i % std::size_t(g.columns), line = i / std::size_t(g.columns);
        const double y = box.y0 + g.pad + g.row * (line + 0.5);
        const double x0 = box.x0 + g.pad + g.column_w * column, x1 = x0 + g.sample;
        if (s.line)
            canvas.drawLine({x0, y}, {x1, y}, seriesStroke(s));
        if (s.markers)
            canvas.drawMarker(markerOf(s, g.entries[i]), {(x0 + x1) / 2, y}, kMarkerSize, s.colour, kWhite, 1.25);
        canvas.drawText(s.label, {x1 + 10, y}, {kLegendSize, kText, Align::left, VAlign::middle});
    }
}

// ---- PNG ----------------------------------------------------------------------------------

void writePng(const std::filesystem::path& file, int width, int height, const std::vector<std::uint8_t>& rgb) {
    const std::string name = file.string();
    std::vector<unsigned char> png;
    const auto append = [](void* context, void* data, int size) {
        auto* out = static_cast<std::vector<unsigned char>*>(context);
        const auto* bytes = static_cast<const unsigned char*>(data);
        out->insert(out->end(), bytes, bytes + size);
    };
    if (!stbi_write_png_to_func(append, &png, width, height, 3, rgb.data(), width * 3))
        throw UserError(name + ": cannot write (the PNG encoder failed)");

    // Under a temporary name first, so a reader never sees half a file.
    std::filesystem::path partial = file;
    partial += ".partial";
    std::FILE* out = std::fopen(partial.c_str(), "wb");
    if (!out)
        throw UserError(name + ": cannot write (" + std::strerror(errno) + ")");
    bool ok = std::fwrite(png.data(), 1, png.size(), out) == png.size();
    int error = ok ? 0 : errno;
    if (std::fclose(out) != 0 && ok)
        ok = false, error = errno;
    std::error_code ec;
    if (!ok) {
        std::filesystem::remove(partial, ec);
        throw UserError(name + ": cannot write (" + std::strerror(error) + ")");
    }
    std::filesystem::rename(partial, file, ec);
    if (ec) {
        std::error_code ignored;
        std::filesystem::remove(partial, ignored);
        throw UserError(name + ": cannot write (" + ec.message() + ")");
    }
}

}  // namespace

// Okabe & Ito's palette for colour blindness, without its yellow (too faint on white).
Colour paletteColour(std::size_t index) {
    constexpr Colour palette[] = {{0, 114, 178},  {213, 94, 0},   {0, 158, 115}, {204, 121, 167},
                                  {230, 159, 0},  {86, 180, 233}, {0, 0, 0}};
    return palette[index % std::size(palette)];
}

double ChartLayout::toPixelX(double x) const {
    return Axis{x_min, x_max, log_x, plot_left, plot_right}.toPixel(x);
}
double ChartLayout::toPixelY(double y) const {
    return Axis{y_min, y_max, log_y, plot_bottom, plot_top}.toPixel(y);
}

// The frame, with room for the legend outside the plot when every corner of the plot would hide
// a point under it (so that the legend covers no point): at the right when the plot keeps half
// the width and the legend fits the plot's height, else below the plot in as many columns as the
// width holds (its rows taken from the plot's height). `g` gets its columns, `box` its place.
Frame frameWithLegend(const Chart& chart, Legend& g, Rect& box) {
    Frame f = frameChart(chart);
    if (g.entries.empty())
        return f;
    const auto [corner, hidden] = legendCorner(chart, f.layout, g);
    box = corner;
    if (hidden <= 0)
        return f;
    const double plot_h = f.layout.plot_bottom - f.layout.plot_top;
    if (chart.width >= 2 * g.w + 200 && g.h <= plot_h) {
        f = frameChart(chart, g.w + 16);
        const double x0 = chart.width - g.w - 12;
        box = {x0, f.layout.plot_top, x0 + g.w, f.layout.plot_top + g.h};
        return f;
    }
    g.columns = std::max(1, static_cast<int>((chart.width - 24) / g.column_w));
    const std::size_t lines = (g.entries.size() + std::size_t(g.columns) - 1) / std::size_t(g.columns);
    g.w = std::round(g.column_w * std::min<std::size_t>(std::size_t(g.columns), g.entries.size()) + g.pad);
    g.h = std::round(2 * g.pad + g.row * lines);
    if (g.h > 0.6 * chart.height)  // it would leave no plot: the best corner after all
        return g.columns = 1, g.w = g.column_w, g.h = std::round(2 * g.pad + g.row * g.entries.size()), f;
    f = frameChart(chart, 0, g.h + 12);
    const double x0 = std::round((chart.width - g.w) / 2);
    box = {x0, chart.height - g.h - 8, x0 + g.w, chart.height - 8.0};
    return f;
}

ChartLayout layoutChart(const Chart& chart) {
    Rect box;
    Legend legend = legendOf(chart);
    return frameWithLegend(chart, legend, box).layout;
}

Image renderChart(const Chart& chart) {
    Legend legend = legendOf(chart);
    Rect legend_box;
    const Frame f = frameWithLegend(chart, legend, legend_box);

    Canvas canvas(chart.width, chart.height);
    drawAxes(canvas, chart, f);
    drawGuides(canvas, chart, f);
    drawSeries(canvas, chart, f.layout);
    const ChartLayout& L = f.layout;
    canvas.strokeRect({L.plot_left - 0.5, L.plot_top - 0.5, L.plot_right + 0.5, L.plot_bottom + 0.5}, kAxis, 1.0);
    if (!L.has_data)
        canvas.drawText("no data", {(L.plot_left + L.plot_right) / 2, (L.plot_top + L.plot_bottom) / 2},
                        {kLabelSize, kNoData, Align::centre, VAlign::middle});
    if (!legend.entries.empty())
        drawLegend(canvas, chart, legend, legend_box);
    return {canvas.width(), canvas.height(), canvas.rgb8()};
}

void writeChartPng(const std::filesystem::path& file, const Chart& chart) {
    const Image image = renderChart(chart);
    writePng(file, image.width, image.height, image.rgb);
}

void writeImagePng(const std::filesystem::path& file, const Image& image, const std::string& title) {
    if (image.width <= 0 || image.height <= 0 ||
        image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3)
        throw std::invalid_argument(file.string() + ": the image's pixels do not match its size " +
                                    std::to_string(image.width) + " x " + std::to_string(image.height));
    if (title.empty()) {
        writePng(file, image.width, image.height, image.rgb);
        return;
    }
    const double size = fittingSize(title, kTitleSize, image.width - 16);
    const int band = static_cast<int>(std::ceil(lineHeight(size) + 24));
    Canvas canvas(image.width, image.height + band);
    canvas.blit(0, band, image.width, image.height, image.rgb);
    canvas.drawText(title, {image.width / 2.0, band / 2.0}, {size, kText, Align::centre, VAlign::middle});
    writePng(file, canvas.width(), canvas.height(), canvas.rgb8());
}

}  // namespace rad::fig
