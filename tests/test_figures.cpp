// The headless charts (sandbox/figures): the PNGs they write, read back pixel by pixel. A
// chart is drawn, written, decoded with stb_image and checked where things must be: the
// series' colours in the plot, a marker on its data point, the guide's dashes on its row,
// dark text in the title band and left of the plot (the rotated y label).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "core/errors.h"
#include "figures/canvas.h"
#include "figures/chart.h"

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

namespace fs = std::filesystem;
using namespace rad::fig;

namespace {

struct Png {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;
    Colour at(int x, int y) const {
        const std::size_t i = 3 * (static_cast<std::size_t>(y) * width + x);
        return {rgb[i], rgb[i + 1], rgb[i + 2]};
    }
};

Png readPng(const fs::path& file) {
    Png png;
    int channels = 0;
    unsigned char* data = stbi_load(file.c_str(), &png.width, &png.height, &channels, 3);
    if (!data)
        return png;
    png.rgb.assign(data, data + static_cast<std::size_t>(png.width) * png.height * 3);
    stbi_image_free(data);
    return png;
}

bool near(Colour a, Colour b, int tolerance) {
    for (int c = 0; c < 3; ++c)
        if (std::abs(a[c] - b[c]) > tolerance)
            return false;
    return true;
}
bool white(Colour c) { return c[0] > 250 && c[1] > 250 && c[2] > 250; }
bool dark(Colour c) { return c[0] + c[1] + c[2] < 3 * 100; }

// Pixels in [x0, x1) x [y0, y1) for which `test` holds.
template <class Test>
int count(const Png& png, int x0, int y0, int x1, int y1, Test test) {
    int n = 0;
    for (int y = std::max(y0, 0); y < std::min(y1, png.height); ++y)
        for (int x = std::max(x0, 0); x < std::min(x1, png.width); ++x)
            n += test(png.at(x, y)) ? 1 : 0;
    return n;
}

// A log-log chart like `radiosity study`'s Pareto plot: two series and a target guide.
Chart paretoChart() {
    Chart chart;
    chart.title = "Error against time";
    chart.x_label = "total time (s)";
    chart.y_label = "error (%)";
    chart.log_x = chart.log_y = true;
    Series a{"hemicube", {0.1, 0.3, 1, 3, 10}, {30, 12, 5, 2, 0.8}, paletteColour(0)};
    a.line = true;
    Series b{"exact", {0.2, 0.6, 2, 6, 20}, {20, 6, 1.5, 0.5, 0.2}, paletteColour(1)};
    chart.series = {a, b};
    chart.guides = {{1.0, "1%"}};
    return chart;
}

class Figures : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("rad_figures_" + std::to_string(::getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    fs::path dir_;
};

}  // namespace

TEST_F(Figures, LogLogChartShowsSeriesGuideMarkersAndText) {
    const Chart chart = paretoChart();
    const fs::path file = dir_ / "pareto.png";
    writeChartPng(file, chart);
    EXPECT_FALSE(fs::exists(dir_ / "pareto.png.partial"));
    const Png png = readPng(file);
    ASSERT_EQ(png.width, 1280);
    ASSERT_EQ(png.height, 800);

    // Not blank, but mostly white background.
    const int total = png.width * png.height;
    const int inked = count(png, 0, 0, png.width, png.height, [](Colour c) { return !white(c); });
    EXPECT_GT(inked, total / 50);
    EXPECT_LT(inked, total / 2);

    const ChartLayout L = layoutChart(chart);
    ASSERT_TRUE(L.has_data);
    const int left = static_cast<int>(L.plot_left), right = static_cast<int>(L.plot_right);
    const int top = static_cast<int>(L.plot_top), bottom = static_cast<int>(L.plot_bottom);
    EXPECT_GT(left, 40);
    EXPECT_GT(top, 30);
    EXPECT_LT(right, png.width);
    EXPECT_LT(bottom, png.height - 40);

    // The axes hold the data with a margin, padded in log space.
    EXPECT_LT(L.x_min, 0.1);
    EXPECT_GT(L.x_max, 20);
    EXPECT_LT(L.y_min, 0.2);
    EXPECT_GT(L.y_max, 30);
    EXPECT_NEAR(std::log10(0.1) - std::log10(L.x_min), std::log10(L.x_max) - std::log10(20.0), 1e-9);

    // Each series' colour appears in the plot area (markers, and a's line).
    for (const Series& s : chart.series)
        EXPECT_GT(count(png, left, top, right, bottom, [&](Colour c) { return near(c, s.colour, 12); }), 200)
            << s.label;

    // A marker sits on its data point: b's point (2, 1.5) and a's point (0.3, 12).
    for (const auto& [series, index] : {std::pair{1, 2}, std::pair{0, 1}}) {
        const Series& s = chart.series[series];
        const int px = static_cast<int>(std::floor(L.toPixelX(s.x[index])));
        const int py = static_cast<int>(std::floor(L.toPixelY(s.y[index])));
        EXPECT_GE(count(png, px - 2, py - 2, px + 3, py + 3, [&](Colour c) { return near(c, s.colour, 12); }), 20)
            << s.label << " at (" << px << ", " << py << ")";
    }

    // The guide's grey dashes on its row, to the plot's right end.
    const int guide_row = static_cast<int>(std::floor(L.toPixelY(1.0)));
    const auto grey = [](Colour c) { return c[0] == c[1] && c[1] == c[2] && c[0] > 90 && c[0] < 200; };
    EXPECT_GT(count(png, right - 200, guide_row - 1, right, guide_row + 2, grey), 60);
    // Its label right of the plot.
    EXPECT_GT(count(png, right + 4, guide_row - 15, png.width, guide_row + 15, dark), 10);

    // Dark text in the title band and in the y label's strip left of the tick labels.
    EXPECT_GT(count(png, 0, 0, png.width, top - 5, dark), 100);
    EXPECT_GT(count(png, 0, top, 40, bottom, dark), 50);
    // And below the plot (tick labels and the x label).
    EXPECT_GT(count(png, left, bottom + 5, right, png.height, dark), 200);
}

TEST_F(Figures, LinearChartDrawsLinesAndDashes) {
    Chart chart;
    chart.title = "Residual";
    chart.x_label = "iteration";
    chart.y_label = "unshot power (W)";
    Series solid{"southwell", {}, {}, paletteColour(2)};
    Series dashed{"jacobi", {}, {}, paletteColour(3)};
    for (int i = 0; i <= 20; ++i) {
        solid.x.push_back(i), solid.y.push_back(100.0 - 4 * i);
        dashed.x.push_back(i), dashed.y.push_back(50.0 + std::sin(i));
    }
    solid.line = dashed.line = true;
    solid.markers = dashed.markers = false;
    dashed.dashed = true;
    chart.series = {solid, dashed};
    writeChartPng(dir_ / "linear.png", chart);
    const Png png = readPng(dir_ / "linear.png");
    ASSERT_EQ(png.width, 1280);
    const ChartLayout L = layoutChart(chart);
    EXPECT_FALSE(L.log_x || L.log_y);
    EXPECT_LT(L.x_min, 0.0);
    EXPECT_GT(L.x_max, 20.0);
    // The solid line passes through the middle of its run; the dashed one has gaps along it.
    const int column = static_cast<int>(L.toPixelX(10.0));
    const int row = static_cast<int>(L.toPixelY(60.0));
    EXPECT_GT(count(png, column - 1, row - 3, column + 2, row + 4, [&](Colour c) { return near(c, solid.colour, 30); }),
              2);
    int on = 0, off = 0;
    for (int x = static_cast<int>(L.toPixelX(2.0)); x < static_cast<int>(L.toPixelX(18.0)); ++x) {
        const int y = static_cast<int>(L.toPixelY(50.0 + std::sin((x - L.toPixelX(0)) / (L.toPixelX(1) - L.toPixelX(0)))));
        (count(png, x, y - 4, x + 1, y + 5, [&](Colour c) { return near(c, dashed.colour, 40); }) > 0 ? on : off) += 1;
    }
    EXPECT_GT(on, 50);
    EXPECT_GT(off, 20);
}

TEST_F(Figures, ChartWithoutValidPointsShowsEmptyAxes) {
    Chart chart;
    chart.title = "Nothing yet";
    chart.log_y = true;
    chart.series = {Series{"broken", {1, 2, NAN}, {-1, 0, 3}, paletteColour(0)}};
    const fs::path file = dir_ / "empty.png";
    writeChartPng(file, chart);
    const Png png = readPng(file);
    ASSERT_EQ(png.width, 1280);
    const ChartLayout L = layoutChart(chart);
    EXPECT_FALSE(L.has_data);
    // The frame and "no data" in the middle of the plot.
    const int cx = static_cast<int>((L.plot_left + L.plot_right) / 2), cy = static_cast<int>((L.plot_top + L.plot_bottom) / 2);
    EXPECT_GT(count(png, cx - 60, cy - 15, cx + 60, cy + 15, [](Colour c) { return !white(c); }), 50);
    EXPECT_GT(count(png, static_cast<int>(L.plot_left), static_cast<int>(L.plot_top), static_cast<int>(L.plot_left) + 1,
                    static_cast<int>(L.plot_bottom), dark),
              static_cast<int>(L.plot_bottom - L.plot_top) - 2);
}

TEST_F(Figures, UnwritableFileThrowsUserErrorNamingIt) {
    const fs::path file = dir_ / "missing_folder" / "chart.png";
    try {
        writeChartPng(file, paretoChart());
        FAIL() << "no exception";
    } catch (const rad::UserError& e) {
        EXPECT_NE(std::string(e.what()).find(file.string() + ": cannot write ("), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir_ / "missing_folder"));
    Image image{2, 2, std::vector<std::uint8_t>(12, 128)};
    EXPECT_THROW(writeImagePng(file, image, "title"), rad::UserError);
    image.rgb.pop_back();
    EXPECT_THROW(writeImagePng(dir_ / "bad.png", image), std::invalid_argument);
}

TEST_F(Figures, Utf8TextRenders) {
    // Decoding: two-byte Czech letters, a three-byte dash, a malformed byte.
    EXPECT_EQ(decodeUtf8("čas (s)"), U"čas (s)");
    EXPECT_EQ(decodeUtf8("chyba – ž"), U"chyba \u2013 \u017E");
    EXPECT_EQ(decodeUtf8("a\xC4"), U"a\uFFFD");
    EXPECT_EQ(decodeUtf8("\xC0\xAF"), U"\uFFFD\uFFFD");  // overlong '/'

    // A Czech title yields dark pixels in the title band.
    Chart chart = paretoChart();
    chart.title = "Chyba proti času: žluťoučký kůň";
    const fs::path file = dir_ / "czech.png";
    writeChartPng(file, chart);
    const Png png = readPng(file);
    ASSERT_EQ(png.width, 1280);
    EXPECT_GT(count(png, 0, 0, png.width, static_cast<int>(layoutChart(chart).plot_top) - 5, dark), 300);

    // The caron of "č" is drawn above the "c" (a glyph of its own, not a missing-glyph box).
    const auto ink_rows = [](std::string_view text) {
        Canvas canvas(60, 60);
        canvas.drawText(text, {10, 45}, {30.0});
        int top = 60;
        for (int y = 0; y < 60; ++y)
            for (int x = 0; x < 60; ++x)
                if (dark(canvas.pixel(x, y)))
                    top = std::min(top, y);
        return top;
    };
    EXPECT_LT(ink_rows("č"), ink_rows("c") - 4);
    EXPECT_NEAR(textWidth("č", 30.0), textWidth("c", 30.0), 0.5);
}

TEST_F(Figures, ImageGetsATitleBand) {
    Image image{200, 100, {}};
    for (int i = 0; i < 200 * 100; ++i)
        image.rgb.insert(image.rgb.end(), {200, 40, 40});
    writeImagePng(dir_ / "plain.png", image);
    const Png plain = readPng(dir_ / "plain.png");
    EXPECT_EQ(plain.width, 200);
    EXPECT_EQ(plain.height, 100);
    EXPECT_EQ(plain.rgb, image.rgb);

    writeImagePng(dir_ / "titled.png", image, "Cornellův box");
    const Png titled = readPng(dir_ / "titled.png");
    ASSERT_EQ(titled.width, 200);
    ASSERT_GT(titled.height, 120);
    const int band = titled.height - 100;
    EXPECT_GT(count(titled, 0, 0, 200, band, dark), 50);
    EXPECT_EQ(count(titled, 0, band, 200, titled.height, [](Colour c) { return c == Colour{200, 40, 40}; }), 200 * 100);
}

TEST(FigureCanvas, LinesAndMarkersAreAntiAliased) {
    Canvas canvas(40, 40);
    // A 1-pixel horizontal line on pixel centres covers its row and nothing else.
    canvas.drawLine({5, 10.5}, {35, 10.5}, {{0, 0, 0}, 1.0});
    EXPECT_EQ(canvas.pixel(20, 10), (Colour{0, 0, 0}));
    EXPECT_EQ(canvas.pixel(20, 9), (Colour{255, 255, 255}));
    EXPECT_EQ(canvas.pixel(20, 11), (Colour{255, 255, 255}));
    // A diagonal has partly covered pixels beside it.
    canvas.drawLine({5, 20}, {35, 30}, {{0, 0, 0}, 2.0});
    int partial = 0;
    for (int y = 15; y < 35; ++y)
        for (int x = 5; x < 35; ++x) {
            const int v = canvas.pixel(x, y)[0];
            partial += v > 20 && v < 235;
        }
    EXPECT_GT(partial, 20);
    // A filled marker: solid centre, white outside.
    canvas.drawMarker(Marker::diamond, {20.5, 4.5}, 7.0, {255, 0, 0});
    EXPECT_EQ(canvas.pixel(20, 4), (Colour{255, 0, 0}));
    EXPECT_EQ(canvas.pixel(26, 4), (Colour{255, 255, 255}));
}
