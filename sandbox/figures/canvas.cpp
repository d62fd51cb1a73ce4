// The software canvas (canvas.h): coverage-layer shapes and stb_truetype text.
#include "figures/canvas.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <numbers>

#include "core/errors.h"

// The font rasteriser, private to this file.
#define STBTT_STATIC
#define STB_TRUETYPE_IMPLEMENTATION
#include <stb_truetype.h>

namespace rad::fig {

namespace {

constexpr const char* kFontFile = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

float clamp01(double v) { return static_cast<float>(std::clamp(v, 0.0, 1.0)); }

// DejaVu Sans, read once for the whole program.
class Font {
public:
    Font() {
        std::ifstream in(kFontFile, std::ios::binary);
        if (in)
            data_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
        if (data_.empty())
            throw UserError(std::string(kFontFile) +
                            ": font not found (the figures need it: install the Debian package fonts-dejavu-core)");
        if (!stbtt_InitFont(&info_, data_.data(), stbtt_GetFontOffsetForIndex(data_.data(), 0)))
            throw UserError(std::string(kFontFile) + ": not a TrueType font (reinstall fonts-dejavu-core)");
        stbtt_GetFontVMetrics(&info_, &ascent_, &descent_, &line_gap_);
    }

    // Font units to pixels for an em of `size` pixels.
    float scale(double size) const { return stbtt_ScaleForMappingEmToPixels(&info_, static_cast<float>(size)); }
    double ascent(double size) const { return ascent_ * scale(size); }
    double descent(double size) const { return -descent_ * scale(size); }

    // One glyph of a laid-out line: its index and its pen position (pixels from the line's start).
    struct Placed {
        int glyph;
        double x;
    };
    // Lays out a line: glyph positions with kerning; returns the advance width.
    double layout(std::string_view text, double size, std::vector<Placed>& placed) const {
        const float s = scale(size);
        double pen = 0.0;
        int previous = -1;
        for (char32_t code : decodeUtf8(text)) {
            const int glyph = stbtt_FindGlyphIndex(&info_, static_cast<int>(code));
            if (previous >= 0)
                pen += s * stbtt_GetGlyphKernAdvance(&info_, previous, glyph);
            placed.push_back({glyph, pen});
            int advance = 0, bearing = 0;
            stbtt_GetGlyphHMetrics(&info_, glyph, &advance, &bearing);
            pen += s * advance;
            previous = glyph;
        }
        return pen;
    }

    // Adds a glyph's coverage to `mask` (stride columns, `rows` rows) with its pen at column x
    // (fractional: rendered with that sub-pixel shift) and the baseline at row `baseline`.
    void rasterise(int glyph, double size, double x, int baseline, std::vector<float>& mask, int stride,
                   int rows) const {
        const float s = scale(size);
        const int ix = static_cast<int>(std::floor(x));
        const float shift = static_cast<float>(x - ix);
        int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
        stbtt_GetGlyphBitmapBoxSubpixel(&info_, glyph, s, s, shift, 0.0f, &x0, &y0, &x1, &y1);
        const int w = x1 - x0, h = y1 - y0;
        if (w <= 0 || h <= 0)
            return;
        std::vector<unsigned char> bitmap(static_cast<std::size_t>(w) * h);
        stbtt_MakeGlyphBitmapSubpixel(&info_, bitmap.data(), w, h, w, s, s, shift, 0.0f, glyph);
        for (int j = 0; j < h; ++j) {
            const int row = baseline + y0 + j;
            if (row < 0 || row >= rows)
                continue;
            for (int i = 0; i < w; ++i) {
                const int column = ix + x0 + i;
                if (column < 0 || column >= stride)
                    continue;
                float& m = mask[static_cast<std::size_t>(row) * stride + column];
                m = std::min(1.0f, m + bitmap[static_cast<std::size_t>(j) * w + i] / 255.0f);
            }
        }
    }

private:
    std::vector<unsigned char> data_;
    stbtt_fontinfo info_{};
    int ascent_ = 0, descent_ = 0, line_gap_ = 0;
};

const Font& font() {
    static const Font instance;  // a failed load throws, and is retried on the next call
    return instance;
}

}  // namespace

std::u32string decodeUtf8(std::string_view text) {
    std::u32string out;
    const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
    for (std::size_t i = 0; i < text.size();) {
        const unsigned char lead = byte(i);
        int length = 0;
        char32_t code = 0;
        if (lead < 0x80) {
            length = 1, code = lead;
        } else if ((lead & 0xE0) == 0xC0) {
            length = 2, code = lead & 0x1F;
        } else if ((lead & 0xF0) == 0xE0) {
            length = 3, code = lead & 0x0F;
        } else if ((lead & 0xF8) == 0xF0) {
            length = 4, code = lead & 0x07;
        }
        bool valid = length > 0 && i + length <= text.size();
        for (int k = 1; valid && k < length; ++k) {
            valid = (byte(i + k) & 0xC0) == 0x80;
            code = (code << 6) | (byte(i + k) & 0x3F);
        }
        // Overlong forms, surrogates and values above U+10FFFF are malformed too.
        constexpr char32_t smallest[] = {0, 0, 0x80, 0x800, 0x10000};
        if (valid && (code < smallest[length] || (code >= 0xD800 && code <= 0xDFFF) || code > 0x10FFFF))
            valid = false;
        if (valid) {
            out.push_back(code);
            i += length;
        } else {
            out.push_back(U'\uFFFD');
            i += 1;
        }
    }
    return out;
}

double textWidth(std::string_view text, double size) {
    std::vector<Font::Placed> placed;
    return font().layout(text, size, placed);
}
double fontAscent(double size) { return font().ascent(size); }
double fontDescent(double size) { return font().descent(size); }

Canvas::Canvas(int width, int height, Colour background)
    : width_(std::max(width, 1)), height_(std::max(height, 1)) {
    const std::size_t n = static_cast<std::size_t>(width_) * height_;
    pixels_.resize(3 * n);
    for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c)
            pixels_[3 * i + c] = background[c] / 255.0f;
    layer_.assign(n, 0.0f);
    dirty_x0_ = width_, dirty_y0_ = height_, dirty_x1_ = -1, dirty_y1_ = -1;
    resetClip();
}

void Canvas::setClip(const Rect& clip) {
    clip_x0_ = std::clamp(static_cast<int>(std::floor(clip.x0)), 0, width_);
    clip_y0_ = std::clamp(static_cast<int>(std::floor(clip.y0)), 0, height_);
    clip_x1_ = std::clamp(static_cast<int>(std::ceil(clip.x1)), 0, width_);
    clip_y1_ = std::clamp(static_cast<int>(std::ceil(clip.y1)), 0, height_);
}

void Canvas::resetClip() { clip_x0_ = 0, clip_y0_ = 0, clip_x1_ = width_, clip_y1_ = height_; }

void Canvas::cover(int x, int y, float coverage) {
    if (coverage <= 0.0f || x < clip_x0_ || x >= clip_x1_ || y < clip_y0_ || y >= clip_y1_)
        return;
    float& c = layer_[static_cast<std::size_t>(y) * width_ + x];
    c = std::max(c, coverage);
    dirty_x0_ = std::min(dirty_x0_, x), dirty_x1_ = std::max(dirty_x1_, x);
    dirty_y0_ = std::min(dirty_y0_, y), dirty_y1_ = std::max(dirty_y1_, y);
}

void Canvas::composite(Colour colour, double opacity) {
    const float rgb[3] = {colour[0] / 255.0f, colour[1] / 255.0f, colour[2] / 255.0f};
    for (int y = dirty_y0_; y <= dirty_y1_; ++y)
        for (int x = dirty_x0_; x <= dirty_x1_; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * width_ + x;
            const float a = layer_[i] * static_cast<float>(opacity);  // the pixel's share of the colour
            layer_[i] = 0.0f;
            if (a <= 0.0f)
                continue;
            for (int c = 0; c < 3; ++c)
                pixels_[3 * i + c] += a * (rgb[c] - pixels_[3 * i + c]);
        }
    dirty_x0_ = width_, dirty_y0_ = height_, dirty_x1_ = -1, dirty_y1_ = -1;
}

// Exact area coverage: the overlap of each pixel's square with the rectangle.
void Canvas::coverRect(const Rect& r) {
    const int x0 = std::max(static_cast<int>(std::floor(r.x0)), clip_x0_);
    const int x1 = std::min(static_cast<int>(std::ceil(r.x1)), clip_x1_);
    const int y0 = std::max(static_cast<int>(std::floor(r.y0)), clip_y0_);
    const int y1 = std::min(static_cast<int>(std::ceil(r.y1)), clip_y1_);
    for (int y = y0; y < y1; ++y) {
        const double cy = std::min<double>(y + 1, r.y1) - std::max<double>(y, r.y0);
        for (int x = x0; x < x1; ++x) {
            const double cx = std::min<double>(x + 1, r.x1) - std::max<double>(x, r.x0);
            cover(x, y, clamp01(cx * cy));
        }
    }
}

// A capsule: every point within half_width of the segment. Lines thinner than a pixel keep a
// one-pixel footprint and fade instead.
void Canvas::coverSegment(Point a, Point b, double half_width) {
    const double reach = std::max(half_width, 0.5);
    const double fade = std::min(1.0, 2.0 * half_width);
    const int x0 = std::max(static_cast<int>(std::floor(std::min(a.x, b.x) - reach - 1)), clip_x0_);
    const int x1 = std::min(static_cast<int>(std::ceil(std::max(a.x, b.x) + reach + 1)), clip_x1_);
    const int y0 = std::max(static_cast<int>(std::floor(std::min(a.y, b.y) - reach - 1)), clip_y0_);
    const int y1 = std::min(static_cast<int>(std::ceil(std::max(a.y, b.y) + reach + 1)), clip_y1_);
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double length2 = dx * dx + dy * dy;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const double px = x + 0.5 - a.x, py = y + 0.5 - a.y;
            const double t = length2 > 0 ? std::clamp((px * dx + py * dy) / length2, 0.0, 1.0) : 0.0;
            const double distance = std::hypot(px - t * dx, py - t * dy);  // to the nearest point of the segment
            cover(x, y, clamp01(reach + 0.5 - distance) * static_cast<float>(fade));
        }
}

// A convex polygon grown by `grow` pixels: the signed distance to it is the largest signed
// distance to the lines of its edges (exact along the edges, mitred at the corners).
void Canvas::coverConvex(const std::vector<Point>& polygon, double grow) {
    const std::size_t n = polygon.size();
    if (n < 3)
        return;
    double area2 = 0.0;  // twice the signed area: its sign is the winding
    for (std::size_t i = 0; i < n; ++i) {
        const Point& p = polygon[i];
        const Point& q = polygon[(i + 1) % n];
        area2 += p.x * q.y - q.x * p.y;
    }
    const double orientation = area2 >= 0 ? 1.0 : -1.0;
    struct Edge {
        Point origin;
        double nx, ny;  // outward unit normal
    };
    std::vector<Edge> edges;
    double x_lo = polygon[0].x, x_hi = x_lo, y_lo = polygon[0].y, y_hi = y_lo;
    for (std::size_t i = 0; i < n; ++i) {
        const Point& p = polygon[i];
        const Point& q = polygon[(i + 1) % n];
        const double length = std::hypot(q.x - p.x, q.y - p.y);
        if (length > 0)
            edges.push_back({p, orientation * (q.y - p.y) / length, -orientation * (q.x - p.x) / length});
        x_lo = std::min(x_lo, p.x), x_hi = std::max(x_hi, p.x);
        y_lo = std::min(y_lo, p.y), y_hi = std::max(y_hi, p.y);
    }
    // Mitred corners reach beyond the grown box; a sharp triangle's corner at most 2 * grow.
    const double margin = 2.0 * grow + 1.5;
    const int x0 = std::max(static_cast<int>(std::floor(x_lo - margin)), clip_x0_);
    const int x1 = std::min(static_cast<int>(std::ceil(x_hi + margin)), clip_x1_);
    const int y0 = std::max(static_cast<int>(std::floor(y_lo - margin)), clip_y0_);
    const int y1 = std::min(static_cast<int>(std::ceil(y_hi + margin)), clip_y1_);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            double distance = -1e30;
            for (const Edge& e : edges)
                distance = std::max(distance, (x + 0.5 - e.origin.x) * e.nx + (y + 0.5 - e.origin.y) * e.ny);
            cover(x, y, clamp01(0.5 - (distance - grow)));
        }
}

void Canvas::coverDisc(Point centre, double radius) {
    const int x0 = std::max(static_cast<int>(std::floor(centre.x - radius - 1)), clip_x0_);
    const int x1 = std::min(static_cast<int>(std::ceil(centre.x + radius + 1)), clip_x1_);
    const int y0 = std::max(static_cast<int>(std::floor(centre.y - radius - 1)), clip_y0_);
    const int y1 = std::min(static_cast<int>(std::ceil(centre.y + radius + 1)), clip_y1_);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
            cover(x, y, clamp01(radius + 0.5 - std::hypot(x + 0.5 - centre.x, y + 0.5 - centre.y)));
}

void Canvas::fillRect(const Rect& rect, Colour colour, double opacity) {
    coverRect(rect);
    composite(colour, opacity);
}

void Canvas::strokeRect(const Rect& r, Colour colour, double width) {
    coverRect({r.x0, r.y0, r.x1, r.y0 + width});
    coverRect({r.x0, r.y1 - width, r.x1, r.y1});
    coverRect({r.x0, r.y0, r.x0 + width, r.y1});
    coverRect({r.x1 - width, r.y0, r.x1, r.y1});
    composite(colour, 1.0);
}

void Canvas::drawLine(Point a, Point b, const Stroke& stroke) { drawPolyline({a, b}, stroke); }

void Canvas::drawPolyline(const std::vector<Point>& points, const Stroke& stroke) {
    const double half_width = 0.5 * stroke.width;
    if (points.size() == 1)
        coverSegment(points[0], points[0], half_width);
    const bool dashed = stroke.dash >= 0.5 && stroke.gap >= 0.5;  // finer patterns: a solid line
    bool on = true;                   // in a dash (not a gap)
    double left = stroke.dash;        // of the current dash or gap
    for (std::size_t i = 1; i < points.size(); ++i) {
        const Point p = points[i - 1], q = points[i];
        if (!dashed) {
            coverSegment(p, q, half_width);
            continue;
        }
        const double length = std::hypot(q.x - p.x, q.y - p.y);
        const auto along = [&](double s) {
            const double t = length > 0 ? s / length : 0.0;
            return Point{p.x + t * (q.x - p.x), p.y + t * (q.y - p.y)};
        };
        for (double s = 0.0; s < length;) {
            const double step = std::min(left, length - s);
            if (on)
                coverSegment(along(s), along(s + step), half_width);
            s += step;
            left -= step;
            if (left <= 1e-9) {
                on = !on;
                left = on ? stroke.dash : stroke.gap;
            }
        }
    }
    composite(stroke.colour, stroke.opacity);
}

void Canvas::drawMarker(Marker shape, Point c, double size, Colour colour, Colour outline, double outline_width) {
    const double r = 0.5 * size;  // the circle's radius; the other shapes have the same area
    const double pi = std::numbers::pi;
    std::vector<Point> polygon;
    switch (shape) {
    case Marker::automatic:
    case Marker::circle:
        break;
    case Marker::square: {
        const double h = r * std::sqrt(pi) / 2;
        polygon = {{c.x - h, c.y - h}, {c.x + h, c.y - h}, {c.x + h, c.y + h}, {c.x - h, c.y + h}};
        break;
    }
    case Marker::triangle: {  // pointing up, centred on its centroid
        const double R = r * std::sqrt(4 * pi / (3 * std::sqrt(3.0)));
        const double s = R * std::sqrt(3.0) / 2;
        polygon = {{c.x, c.y - R}, {c.x + s, c.y + R / 2}, {c.x - s, c.y + R / 2}};
        break;
    }
    case Marker::diamond: {
        const double d = r * std::sqrt(pi / 2);
        polygon = {{c.x, c.y - d}, {c.x + d, c.y}, {c.x, c.y + d}, {c.x - d, c.y}};
        break;
    }
    }
    for (int pass = outline_width > 0 ? 0 : 1; pass < 2; ++pass) {
        const double grow = pass == 0 ? outline_width : 0.0;
        if (polygon.empty())
            coverDisc(c, r + grow);
        else
            coverConvex(polygon, grow);
        composite(pass == 0 ? outline : colour, 1.0);
    }
}

void Canvas::drawText(std::string_view text, Point anchor, const TextStyle& style) {
    const Font& f = font();
    std::vector<Font::Placed> placed;
    const double advance = f.layout(text, style.size, placed);
    if (placed.empty())
        return;
    const double ascent = f.ascent(style.size), descent = f.descent(style.size);

    // The line in its own frame: the anchor at (0, 0), x along the text, y down across it.
    const double start = style.align == Align::left ? 0.0 : style.align == Align::centre ? -advance / 2 : -advance;
    double baseline = 0.0;
    switch (style.valign) {
    case VAlign::top: baseline = ascent; break;
    case VAlign::middle: baseline = (ascent - descent) / 2; break;
    case VAlign::baseline: baseline = 0.0; break;
    case VAlign::bottom: baseline = -descent; break;
    }
    // The mask covers the line box with a margin (glyphs may overhang their advance a little).
    const int margin = static_cast<int>(std::ceil(style.size * 0.3)) + 2;
    const int mx0 = static_cast<int>(std::floor(start)) - margin;
    const int my0 = static_cast<int>(std::floor(baseline - ascent)) - margin;
    const int columns = static_cast<int>(std::ceil(advance)) + 2 * margin + 2;
    const int rows = static_cast<int>(std::ceil(ascent + descent)) + 2 * margin + 2;
    std::vector<float> mask(static_cast<std::size_t>(columns) * rows, 0.0f);
    const int baseline_row = static_cast<int>(std::lround(baseline)) - my0;  // on a whole pixel: crisp stems
    for (const Font::Placed& g : placed)
        f.rasterise(g.glyph, style.size, start + g.x - mx0, baseline_row, mask, columns, rows);

    // Into the canvas: a mask pixel (i, j) of the frame covers [i, i+1] x [j, j+1] around the
    // anchor (rounded to a whole pixel); rotated counter-clockwise, (u, v) goes to (v, -u).
    const int ax = static_cast<int>(std::lround(anchor.x)), ay = static_cast<int>(std::lround(anchor.y));
    const float rgb[3] = {style.colour[0] / 255.0f, style.colour[1] / 255.0f, style.colour[2] / 255.0f};
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < columns; ++i) {
            const float a = mask[static_cast<std::size_t>(j) * columns + i];
            if (a <= 0.0f)
                continue;
            const int u = mx0 + i, v = my0 + j;
            const int x = style.vertical ? ax + v : ax + u;
            const int y = style.vertical ? ay - u - 1 : ay + v;
            if (x < 0 || x >= width_ || y < 0 || y >= height_)
                continue;
            float* p = &pixels_[3 * (static_cast<std::size_t>(y) * width_ + x)];
            for (int c = 0; c < 3; ++c)
                p[c] += a * (rgb[c] - p[c]);
        }
}

Colour Canvas::pixel(int x, int y) const {
    const float* p = &pixels_[3 * (static_cast<std::size_t>(y) * width_ + x)];
    Colour out;
    for (int c = 0; c < 3; ++c)
        out[c] = static_cast<std::uint8_t>(std::lround(std::clamp(p[c], 0.0f, 1.0f) * 255.0f));
    return out;
}

std::vector<std::uint8_t> Canvas::rgb8() const {
    std::vector<std::uint8_t> out(pixels_.size());
    for (std::size_t i = 0; i < pixels_.size(); ++i)
        out[i] = static_cast<std::uint8_t>(std::lround(std::clamp(pixels_[i], 0.0f, 1.0f) * 255.0f));
    return out;
}

void Canvas::blit(int x0, int y0, int width, int height, const std::vector<std::uint8_t>& rgb) {
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const int cx = x0 + x, cy = y0 + y;
            if (cx < 0 || cx >= width_ || cy < 0 || cy >= height_)
                continue;
            for (int c = 0; c < 3; ++c)
                pixels_[3 * (static_cast<std::size_t>(cy) * width_ + cx) + c] =
                    rgb[3 * (static_cast<std::size_t>(y) * width + x) + c] / 255.0f;
        }
}

}  // namespace rad::fig
