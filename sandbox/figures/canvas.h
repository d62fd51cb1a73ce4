// A software canvas for the headless figures: RGB pixels in floats, anti-aliased shapes and
// text. Pixel (x, y) covers the square [x, x+1] x [y, y+1], so its centre is (x + 0.5, y + 0.5)
// and y grows downwards. A 1-pixel line on a pixel centre is crisp; elsewhere it is shared.
//
// Anti-aliasing is by distance: a pixel's coverage of a shape is 0.5 minus the signed distance
// of its centre to the shape's edge, clamped to [0, 1] (exact for straight edges at any angle,
// close enough at corners). Each shape is first rasterised into a coverage layer (the maximum
// over its parts) and then blended once, so the joints of a polyline, or overlapping dashes,
// are not darker than its segments.
//
// Text: DejaVu Sans through stb_truetype, UTF-8 decoded to code points, kerned, positioned
// with sub-pixel precision along the line and with the baseline on a whole pixel (crisp
// horizontal stems).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "figures/chart.h"

namespace rad::fig {

struct Point {
    double x = 0, y = 0;
};

// An axis-aligned rectangle in pixel coordinates, [x0, x1] x [y0, y1].
struct Rect {
    double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    double width() const { return x1 - x0; }
    double height() const { return y1 - y0; }
    bool contains(Point p) const { return p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1; }
};

// How a line is drawn: its width in pixels and, when dash and gap are set (half a pixel or
// more), dashes of that length separated by gaps; the pattern runs on across a polyline's
// vertices. Ends and joints are round (a dash's round ends add half the width to it).
struct Stroke {
    Colour colour{0, 0, 0};
    double width = 1.0;
    double dash = 0.0, gap = 0.0;
    double opacity = 1.0;
};

enum class Align { left, centre, right };            // along the line of text
enum class VAlign { top, middle, baseline, bottom };  // across it (top/bottom of the font's line box)

struct TextStyle {
    double size = 18.0;  // the em size in pixels, as CSS's font-size (a line is about 1.17 of it)
    Colour colour{30, 30, 30};
    Align align = Align::left;
    VAlign valign = VAlign::baseline;
    bool vertical = false;  // rotated 90 degrees counter-clockwise: reads from bottom to top
};

// UTF-8 to code points; a malformed or truncated sequence gives U+FFFD for each bad byte.
std::u32string decodeUtf8(std::string_view text);

// The advance width of a line of text in pixels, and the font's ascent (above the baseline)
// and descent (below it, positive) at a size. These load the font: they throw rad::UserError
// naming the font file and its Debian package when it is missing.
double textWidth(std::string_view text, double size);
double fontAscent(double size);
double fontDescent(double size);

class Canvas {
public:
    Canvas(int width, int height, Colour background = {255, 255, 255});

    int width() const { return width_; }
    int height() const { return height_; }

    // Shapes outside the clip rectangle are cut off (default: the whole canvas).
    void setClip(const Rect& clip);
    void resetClip();

    // A filled rectangle with exact area coverage at its edges.
    void fillRect(const Rect& rect, Colour colour, double opacity = 1.0);
    // The outline of a rectangle, drawn inside it (a 1-pixel frame on whole-pixel edges is crisp).
    void strokeRect(const Rect& rect, Colour colour, double width = 1.0);
    void drawLine(Point a, Point b, const Stroke& stroke);
    void drawPolyline(const std::vector<Point>& points, const Stroke& stroke);

    // A filled marker of `size` pixels across (a circle's diameter; the other shapes have the
    // same area; `automatic` draws a circle), ringed by `outline_width` pixels of `outline`
    // (none when 0), which keeps overlapping markers apart.
    void drawMarker(Marker shape, Point centre, double size, Colour colour, Colour outline = {255, 255, 255},
                    double outline_width = 0.0);

    // A line of text anchored at (x, y) as the style says.
    void drawText(std::string_view text, Point anchor, const TextStyle& style);

    Colour pixel(int x, int y) const;
    // The pixels as 8-bit RGB, row 0 at the top.
    std::vector<std::uint8_t> rgb8() const;
    // Copies an 8-bit RGB image (width * height * 3) with its top left corner at (x, y).
    void blit(int x, int y, int width, int height, const std::vector<std::uint8_t>& rgb);

private:
    // The coverage layer: cover() raises a pixel's coverage, composite() blends the layer in
    // one colour and clears it.
    void cover(int x, int y, float coverage);
    void composite(Colour colour, double opacity);
    void coverRect(const Rect& rect);
    void coverSegment(Point a, Point b, double half_width);
    void coverConvex(const std::vector<Point>& polygon, double grow);
    void coverDisc(Point centre, double radius);

    int width_, height_;
    std::vector<float> pixels_;  // RGB in [0, 1]
    std::vector<float> layer_;   // coverage, 0 outside the dirty box
    int dirty_x0_, dirty_y0_, dirty_x1_, dirty_y1_;
    int clip_x0_, clip_y0_, clip_x1_, clip_y1_;  // pixels [x0, x1) x [y0, y1)
};

}  // namespace rad::fig
