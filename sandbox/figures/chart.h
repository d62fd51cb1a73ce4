// Charts written straight to PNG, with no display, no OpenGL and no VTK: a small software
// canvas (anti-aliased lines and markers, text from a TrueType font through stb_truetype)
// and an encoder (stb_image_write). Used by `radiosity study` (pareto.png,
// error_vs_elements.png) and by the lessons' headless figures.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace rad::fig {

using Colour = std::array<std::uint8_t, 3>;

// Marker shapes; `automatic` picks by the series' index (circle, square, triangle, diamond), so
// series stay apart in grey print and for colour blindness too.
enum class Marker { automatic, circle, square, triangle, diamond };

// A categorical palette that stays distinct on a projector (and for common colour blindness).
Colour paletteColour(std::size_t index);

struct Series {
    std::string label;           // shown in the legend
    std::vector<double> x, y;    // points (non-finite or, on a log axis, non-positive ones are
                                 // skipped; the polyline breaks there)
    Colour colour{0, 0, 0};
    bool markers = true;         // a marker at each point
    bool line = false;           // a polyline through the points in their order
    double line_width = 2.0;     // pixels
    bool dashed = false;
    Marker marker = Marker::automatic;
};

struct Chart {
    std::string title;
    std::string x_label, y_label;  // with units, e.g. "total time (s)"
    bool log_x = false, log_y = false;
    std::vector<Series> series;
    // Horizontal reference lines (e.g. target errors, the reference's noise), labelled at the right.
    struct Guide {
        double y;
        std::string label;
    };
    std::vector<Guide> guides;
    int width = 1280, height = 800;  // pixels
};

// Renders the chart (axes with ticks at 1-2-5 or decades, grid, labels, legend) and writes a PNG.
// Throws rad::UserError naming the file if it cannot be written.
void writeChartPng(const std::filesystem::path& file, const Chart& chart);

// Where a chart puts its data, as writeChartPng draws it: the plot rectangle in pixels (x to the
// right, y down, pixel (i, j) covering [i, i+1] x [j, j+1]) and the axis ranges it spans.
struct ChartLayout {
    double plot_left = 0, plot_top = 0, plot_right = 0, plot_bottom = 0;
    double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
    bool log_x = false, log_y = false;
    bool has_data = false;  // false: no valid point, the axes are drawn empty with "no data"
    double toPixelX(double x) const;
    double toPixelY(double y) const;
};
ChartLayout layoutChart(const Chart& chart);

// An RGB image drawn by the caller (e.g. a scene rendered by rays), with a title, written as PNG.
struct Image {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;  // width * height * 3, row 0 at the top
};

// The chart's pixels, as writeChartPng writes them.
Image renderChart(const Chart& chart);

// With a title, a white band above the image holds it. Throws rad::UserError naming the file if
// it cannot be written, std::invalid_argument if rgb does not hold width * height pixels.
void writeImagePng(const std::filesystem::path& file, const Image& image, const std::string& title = "");

}  // namespace rad::fig
