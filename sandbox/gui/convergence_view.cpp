// The convergence chart (vtkChartXY) of every run of the session.
#include "convergence_view.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <vtkAxis.h>
#include <vtkBrush.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkRenderer.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>

namespace sandbox {

namespace {
constexpr unsigned char kPalette[][3] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40},
                                         {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {23, 190, 207}};
constexpr std::size_t kMaxPoints = 3000;  // per curve (thinned evenly beyond)
constexpr double kErrorShade = 0.55;      // error curves: the run's colour at 55%
}  // namespace

std::array<unsigned char, 3> chartColour(std::size_t k) {
    const unsigned char* c = kPalette[k % std::size(kPalette)];
    return {c[0], c[1], c[2]};
}

std::array<unsigned char, 3> errorColour(std::size_t k) {
    auto c = chartColour(k);
    for (unsigned char& v : c) v = static_cast<unsigned char>(std::lround(kErrorShade * v));
    return c;
}

ConvergenceView::ConvergenceView() {
    view_ = vtkSmartPointer<vtkContextView>::New();
    view_->SetRenderWindow(window_);
    view_->GetRenderer()->SetBackground(1.0, 1.0, 1.0);
    view_->GetRenderer()->SetBackgroundAlpha(1.0);
    chart_ = vtkSmartPointer<vtkChartXY>::New();
    view_->GetScene()->AddItem(chart_);
    chart_->SetShowLegend(true);
    // Residuals fall from the top left: the legend goes top right, where the curves are
    // only once they have flattened out (labels name the solver with its non-default
    // parameters only, to keep it small).
    chart_->GetLegend()->SetHorizontalAlignment(vtkChartLegend::RIGHT);
    chart_->GetLegend()->SetVerticalAlignment(vtkChartLegend::TOP);
    // See-through: a curve that runs on under the legend (a small chart, a long run) still shows.
    chart_->GetLegend()->GetBrush()->SetOpacityF(0.7);
    chart_->GetAxis(vtkAxis::LEFT)->SetTitle("residual, unshot power");
    chart_->GetAxis(vtkAxis::LEFT)->SetLogScale(true);
    chart_->GetAxis(vtkAxis::BOTTOM)->SetTitle("iteration");
}

ConvergenceView::~ConvergenceView() = default;

void ConvergenceView::setFontScale(float scale) {
    if (scale == font_scale_) return;
    font_scale_ = scale;
    for (int axis : {vtkAxis::LEFT, vtkAxis::BOTTOM}) {
        chart_->GetAxis(axis)->GetLabelProperties()->SetFontSize(int(std::lround(13 * scale)));
        chart_->GetAxis(axis)->GetTitleProperties()->SetFontSize(int(std::lround(14 * scale)));
    }
    chart_->GetLegend()->SetLabelSize(int(std::lround(12 * scale)));
    markDirty();
}

void ConvergenceView::setRuns(const std::vector<RunRecord>& runs) {
    runs_ = runs;
    plots_dirty_ = true;
    markDirty();
}

void ConvergenceView::setMarker(std::size_t run, long iteration) {
    if (run == marker_run_ && iteration == marker_iteration_) return;
    marker_run_ = run;
    marker_iteration_ = iteration;
    plots_dirty_ = true;
    markDirty();
}

void ConvergenceView::setAgainstTime(bool time) {
    if (time == against_time_) return;
    against_time_ = time;
    plots_dirty_ = true;
    markDirty();
}

void ConvergenceView::setShowUnshot(bool show) {
    if (show == show_unshot_) return;
    show_unshot_ = show;
    plots_dirty_ = true;
    markDirty();
}

void ConvergenceView::setErrors(std::vector<std::vector<ErrorPoint>> per_run, double noise_level) {
    errors_ = std::move(per_run);
    noise_level_ = noise_level;
    plots_dirty_ = true;
    markDirty();
}

void ConvergenceView::setDifference(std::vector<DifferencePoint> points) {
    const bool same = points.size() == difference_.size() &&
                      std::equal(points.begin(), points.end(), difference_.begin(), [](const auto& x, const auto& y) {
                          return x.iteration == y.iteration && x.relative == y.relative;
                      });
    if (same) return;
    difference_ = std::move(points);
    plots_dirty_ = true;
    markDirty();
}

void ConvergenceView::setShowError(bool show) {
    if (show == show_error_) return;
    show_error_ = show;
    plots_dirty_ = true;
    markDirty();
}

void ConvergenceView::prepareRender() {
    if (plots_dirty_) rebuild();
}

void ConvergenceView::rebuild() {
    plots_dirty_ = false;
    chart_->ClearPlots();
    chart_->GetAxis(vtkAxis::BOTTOM)->SetTitle(against_time_ ? "time (s)" : "iteration");
    // Values must be positive on a log axis: clamp to a floor far below any tolerance.
    auto positive = [](double v) { return std::isfinite(v) ? std::max(v, 1e-16) : 1e-16; };
    auto column = [](const std::string& name) {
        auto array = vtkSmartPointer<vtkDoubleArray>::New();
        array->SetName(name.c_str());
        return array;
    };
    // One point drawn as a black dot (the shown iteration on a curve).
    auto addMarker = [&](double x, double y, const char* name) {
        auto marker = vtkSmartPointer<vtkTable>::New();
        auto mx = column("marker x");
        mx->InsertNextValue(x);
        auto my = column(name);
        my->InsertNextValue(positive(y));
        marker->AddColumn(mx);
        marker->AddColumn(my);
        vtkPlot* point = chart_->AddPlot(vtkChart::POINTS);
        point->SetInputData(marker, 0, 1);
        point->SetColor(0, 0, 0, 255);
        point->SetWidth(8.0);
        point->SetLegendVisibility(false);
    };
    double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;  // of the error curves
    double y_lo = std::numeric_limits<double>::infinity(), y_hi = 0;       // of every curve drawn
    auto track = [&](vtkDoubleArray* values) {
        for (vtkIdType k = 0; k < values->GetNumberOfTuples(); ++k) {
            y_lo = std::min(y_lo, values->GetValue(k));
            y_hi = std::max(y_hi, values->GetValue(k));
        }
    };
    // The legend names each run once (its residual); the dashed unshot power and the error
    // curves, drawn in every run's colour, are named once, for the last run that has them.
    std::vector<vtkPlot*> error_legend, unshot_legend;
    error_curves_drawn_ = 0;
    for (std::size_t r = 0; r < runs_.size(); ++r) {
        const RunRecord& run = runs_[r];
        const auto c = chartColour(r);
        if (!run.records.empty()) {
            const std::size_t n = run.records.size();
            const std::size_t stride = std::max<std::size_t>(1, n / kMaxPoints);
            auto table = vtkSmartPointer<vtkTable>::New();
            auto x = column(against_time_ ? "time" : "iteration");
            auto residual = column(run.label + " residual");
            auto unshot = column("unshot power");  // named once in the legend, as the error curves
            auto add = [&](const rad::ConvergenceRecord& rec) {
                x->InsertNextValue(against_time_ ? rec.time_s : double(rec.iteration));
                residual->InsertNextValue(positive(rec.residual));
                unshot->InsertNextValue(positive(rec.unshot_power));
            };
            for (std::size_t k = 0; k < n; k += stride) add(run.records[k]);
            if ((n - 1) % stride != 0) add(run.records.back());  // always end on the last record
            table->AddColumn(x);
            table->AddColumn(residual);
            table->AddColumn(unshot);
            if (x->GetNumberOfTuples() >= 2) {  // a line needs two points
                vtkPlot* line = chart_->AddPlot(vtkChart::LINE);
                line->SetInputData(table, 0, 1);
                line->SetColor(c[0], c[1], c[2], 255);
                line->SetWidth(2.0);
                track(residual);
                if (run.shooting && show_unshot_ && std::isfinite(run.records.back().unshot_power)) {
                    track(unshot);
                    vtkPlot* dashed = chart_->AddPlot(vtkChart::LINE);
                    dashed->SetInputData(table, 0, 2);
                    dashed->SetColor(c[0], c[1], c[2], 255);
                    dashed->SetWidth(1.5);
                    dashed->GetPen()->SetLineType(vtkPen::DASH_LINE);
                    unshot_legend.push_back(dashed);
                }
                if (r == marker_run_ && marker_iteration_ >= 0) {
                    // The scrubbed iteration, as one point on the residual curve.
                    auto it = std::lower_bound(run.records.begin(), run.records.end(), marker_iteration_,
                                               [](const rad::ConvergenceRecord& a, long i) { return a.iteration < i; });
                    if (it == run.records.end()) --it;
                    addMarker(against_time_ ? it->time_s : double(it->iteration), it->residual, "shown iteration");
                }
            }
        }
        // The true error of the run's snapshots: worst surface (thick) and mean probe (dashed).
        if (!show_error_ || r >= errors_.size() || errors_[r].size() < 2) continue;
        const std::vector<ErrorPoint>& points = errors_[r];
        auto table = vtkSmartPointer<vtkTable>::New();
        auto x = column(against_time_ ? "time" : "iteration");
        // Named once in the legend (the last run with errors): the colour says whose they are.
        auto worst = column(points.back().faces ? "error, worst face" : "error, worst surface");
        auto probes = column("error, mean probe");
        for (const ErrorPoint& p : points) {
            const double at = against_time_ ? p.time_s : double(p.iteration);
            x->InsertNextValue(at);
            worst->InsertNextValue(positive(p.worst));
            probes->InsertNextValue(positive(p.probe_l1));
            x_lo = std::min(x_lo, at);
            x_hi = std::max(x_hi, at);
        }
        table->AddColumn(x);
        table->AddColumn(worst);
        table->AddColumn(probes);
        track(worst);
        track(probes);
        const auto e = errorColour(r);
        vtkPlot* line = chart_->AddPlot(vtkChart::LINE);
        line->SetInputData(table, 0, 1);
        line->SetColor(e[0], e[1], e[2], 255);
        line->SetWidth(3.5);
        vtkPlot* dashed = chart_->AddPlot(vtkChart::LINE);
        dashed->SetInputData(table, 0, 2);
        dashed->SetColor(e[0], e[1], e[2], 255);
        dashed->SetWidth(2.0);
        dashed->GetPen()->SetLineType(vtkPen::DASH_LINE);
        error_legend.push_back(line);
        error_legend.push_back(dashed);
        ++error_curves_drawn_;
        if (r == marker_run_ && marker_iteration_ >= 0) {
            // The error at the shown iteration: the last snapshot at or before it.
            auto it = std::upper_bound(points.begin(), points.end(), marker_iteration_,
                                       [](long i, const ErrorPoint& p) { return i < p.iteration; });
            if (it != points.begin()) --it;
            addMarker(against_time_ ? it->time_s : double(it->iteration), it->worst, "shown error");
        }
    }
    // Compare mode: the largest difference between the two pipelines, per matched iteration.
    difference_drawn_ = 0;
    if (!difference_.empty()) {
        auto table = vtkSmartPointer<vtkTable>::New();
        auto x = column(against_time_ ? "time" : "iteration");
        auto y = column("|B_A - B_B|, max over elements / max B of non-emitters");
        for (const DifferencePoint& p : difference_) {
            if (!(p.relative > 0)) continue;  // no difference (both B = E at iteration 0): off a log axis
            x->InsertNextValue(against_time_ ? p.time_s : double(p.iteration));
            y->InsertNextValue(p.relative);
        }
        table->AddColumn(x);
        table->AddColumn(y);
        track(y);
        // One point (two direct solvers): a dot; else a line.
        const vtkIdType drawn = x->GetNumberOfTuples();
        if (drawn > 0) {
            vtkPlot* plot = chart_->AddPlot(drawn < 2 ? vtkChart::POINTS : vtkChart::LINE);
            plot->SetInputData(table, 0, 1);
            plot->SetColor(150, 30, 170, 255);
            plot->SetWidth(drawn < 2 ? 10.0f : 3.5f);
        }
        difference_drawn_ = std::size_t(drawn);
    }
    // Each refinement of the mesh (Mesher::refine) as a vertical line at its iteration, in the
    // run's colour, over the height of the curves: the residual jumps there (new rows, a new
    // system), and falls again from the warm start.
    std::vector<vtkPlot*> refinement_legend;
    if (y_hi > 0 && std::isfinite(y_lo))
        for (std::size_t r = 0; r < runs_.size(); ++r) {
            const RunRecord& run = runs_[r];
            const auto c = chartColour(r);
            for (const rad::RefinementRecord& refinement : run.refinements) {
                double at = double(refinement.iteration);
                if (against_time_) {
                    auto it = std::lower_bound(run.records.begin(), run.records.end(), refinement.iteration,
                                               [](const rad::ConvergenceRecord& a, long i) { return a.iteration < i; });
                    if (it == run.records.end()) continue;
                    at = it->time_s;
                }
                auto table = vtkSmartPointer<vtkTable>::New();
                auto x = column("refinement x");
                auto y = column("mesh refined");
                for (double v : {positive(y_lo), y_hi}) {
                    x->InsertNextValue(at);
                    y->InsertNextValue(v);
                }
                table->AddColumn(x);
                table->AddColumn(y);
                vtkPlot* line = chart_->AddPlot(vtkChart::LINE);
                line->SetInputData(table, 0, 1);
                line->SetColor(c[0], c[1], c[2], 255);
                line->SetWidth(1.5);
                line->GetPen()->SetLineType(vtkPen::DASH_DOT_LINE);
                refinement_legend.push_back(line);
            }
        }
    for (std::size_t k = 0; k + 1 < refinement_legend.size(); ++k) refinement_legend[k]->SetLegendVisibility(false);
    if (error_curves_drawn_ > 0 && std::isfinite(noise_level_) && noise_level_ > 0 && x_lo < x_hi) {
        // Twice the reference's noise: below it the reference cannot tell an error from zero.
        auto table = vtkSmartPointer<vtkTable>::New();
        auto x = column("noise x");
        auto y = column("2x reference noise");
        for (double at : {x_lo, x_hi}) {
            x->InsertNextValue(at);
            y->InsertNextValue(noise_level_);
        }
        table->AddColumn(x);
        table->AddColumn(y);
        vtkPlot* line = chart_->AddPlot(vtkChart::LINE);
        line->SetInputData(table, 0, 1);
        line->SetColor(110, 110, 110, 255);
        line->SetWidth(2.0);
        line->GetPen()->SetLineType(vtkPen::DOT_LINE);
    }
    for (std::size_t k = 0; k + 2 < error_legend.size(); ++k) error_legend[k]->SetLegendVisibility(false);
    for (std::size_t k = 0; k + 1 < unshot_legend.size(); ++k) unshot_legend[k]->SetLegendVisibility(false);
    // The error curves flatten out at the top right, where the legend would go: it moves to the
    // bottom left then, where falling curves never are.
    const bool errors = error_curves_drawn_ > 0;
    // No more decades than the axis can label without its labels overlapping (one a decade): a
    // curve that falls further, as a direct solver's residual of 1e-16 does, leaves through the
    // bottom of the plot instead of squeezing every other curve into its top.
    const double plot_h = std::max(60.0, double(height()) - 5.0 * 14.0 * std::max(font_scale_, 0.5f));
    const double most_decades = plot_h / (1.9 * 13.0 * std::max(font_scale_, 0.5f));
    const auto keepDecades = [&](double decades) {
        if (y_hi > 0 && std::isfinite(y_hi)) y_lo = std::max(y_lo, y_hi / std::pow(10.0, std::max(1.0, decades)));
    };
    if (!errors) keepDecades(most_decades - 0.5);
    double axis_lo = y_lo;
    chart_->GetLegend()->SetHorizontalAlignment(errors ? vtkChartLegend::LEFT : vtkChartLegend::RIGHT);
    chart_->GetLegend()->SetVerticalAlignment(errors ? vtkChartLegend::BOTTOM : vtkChartLegend::TOP);
    chart_->GetAxis(vtkAxis::LEFT)->SetTitle(errors ? "relative residual, true error" : "residual, unshot power");
    if (errors) {
        // Room below the curves for the legend: an invisible point extends the log axis down
        // by about the legend's share of the plot's height.
        if (std::isfinite(noise_level_) && noise_level_ > 0) y_lo = std::min(y_lo, noise_level_);
        int entries = 0;
        for (vtkIdType p = 0; p < chart_->GetNumberOfPlots(); ++p) entries += chart_->GetPlot(p)->GetLegendVisibility();
        const double label = chart_->GetLegend()->GetLabelSize();
        const double share = std::min(0.45, (entries * 1.3 * label + 16.0) / plot_h + 0.04);
        keepDecades((most_decades - 0.5) * (1.0 - share));  // the curves above the legend's room
        axis_lo = y_lo;
        if (y_lo > 0 && y_hi > y_lo && std::isfinite(x_lo)) {
            const double decades = std::log10(y_hi / y_lo);
            // Not so many decades that the axis labels (one per decade) would overlap.
            const double extend = std::min(decades * share / (1.0 - share), std::max(0.0, most_decades - decades));
            axis_lo = y_lo / std::pow(10.0, extend);
            auto table = vtkSmartPointer<vtkTable>::New();
            auto x = column("room x");
            x->InsertNextValue(x_lo);
            auto y = column("room for the legend");
            y->InsertNextValue(y_lo / std::pow(10.0, extend));
            table->AddColumn(x);
            table->AddColumn(y);
            vtkPlot* room = chart_->AddPlot(vtkChart::POINTS);
            room->SetInputData(table, 0, 1);
            room->SetColor(255, 255, 255, 0);
            room->SetLegendVisibility(false);
        }
    }
    vtkAxis* left = chart_->GetAxis(vtkAxis::LEFT);
    if (y_hi > 0 && std::isfinite(y_hi) && axis_lo > 0 && axis_lo < y_hi) {
        left->SetBehavior(vtkAxis::FIXED);
        left->SetUnscaledRange(axis_lo, y_hi * 1.5);
    } else {
        left->SetBehavior(vtkAxis::AUTO);
    }
    chart_->RecalculateBounds();
}

}  // namespace sandbox
