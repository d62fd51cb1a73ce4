// The convergence chart (vtkChartXY) of every run of the session.
#include "convergence_view.h"

#include <algorithm>
#include <cmath>

#include <vtkAxis.h>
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
}  // namespace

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
    chart_->GetLegend()->SetLabelSize(int(std::lround(13 * scale)));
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

void ConvergenceView::prepareRender() {
    if (plots_dirty_) rebuild();
}

void ConvergenceView::rebuild() {
    plots_dirty_ = false;
    chart_->ClearPlots();
    chart_->GetAxis(vtkAxis::BOTTOM)->SetTitle(against_time_ ? "time (s)" : "iteration");
    // Values must be positive on a log axis: clamp to a floor far below any tolerance.
    auto positive = [](double v) { return std::isfinite(v) ? std::max(v, 1e-16) : 1e-16; };
    for (std::size_t r = 0; r < runs_.size(); ++r) {
        const RunRecord& run = runs_[r];
        if (run.records.empty()) continue;
        const std::size_t n = run.records.size();
        const std::size_t stride = std::max<std::size_t>(1, n / kMaxPoints);
        auto table = vtkSmartPointer<vtkTable>::New();
        auto x = vtkSmartPointer<vtkDoubleArray>::New();
        x->SetName(against_time_ ? "time" : "iteration");
        auto residual = vtkSmartPointer<vtkDoubleArray>::New();
        residual->SetName((run.label + " residual").c_str());
        auto unshot = vtkSmartPointer<vtkDoubleArray>::New();
        unshot->SetName((run.label + " unshot").c_str());
        for (std::size_t k = 0; k < n; k += stride) {
            const auto& rec = run.records[k];
            x->InsertNextValue(against_time_ ? rec.time_s : double(rec.iteration));
            residual->InsertNextValue(positive(rec.residual));
            unshot->InsertNextValue(positive(rec.unshot_power));
        }
        if ((n - 1) % stride != 0) {  // always end on the last record
            const auto& rec = run.records.back();
            x->InsertNextValue(against_time_ ? rec.time_s : double(rec.iteration));
            residual->InsertNextValue(positive(rec.residual));
            unshot->InsertNextValue(positive(rec.unshot_power));
        }
        table->AddColumn(x);
        table->AddColumn(residual);
        table->AddColumn(unshot);
        const unsigned char* c = kPalette[r % std::size(kPalette)];
        if (x->GetNumberOfTuples() < 2) continue;  // a line needs two points
        vtkPlot* line = chart_->AddPlot(vtkChart::LINE);
        line->SetInputData(table, 0, 1);
        line->SetColor(c[0], c[1], c[2], 255);
        line->SetWidth(2.0);
        if (run.shooting && show_unshot_ && std::isfinite(run.records.back().unshot_power)) {
            vtkPlot* dashed = chart_->AddPlot(vtkChart::LINE);
            dashed->SetInputData(table, 0, 2);
            dashed->SetColor(c[0], c[1], c[2], 255);
            dashed->SetWidth(1.5);
            dashed->GetPen()->SetLineType(vtkPen::DASH_LINE);
        }
        if (r == marker_run_ && marker_iteration_ >= 0) {
            // The scrubbed iteration, as one point on the residual curve.
            auto it = std::lower_bound(run.records.begin(), run.records.end(), marker_iteration_,
                                       [](const rad::ConvergenceRecord& a, long i) { return a.iteration < i; });
            if (it == run.records.end()) --it;
            auto marker = vtkSmartPointer<vtkTable>::New();
            auto mx = vtkSmartPointer<vtkDoubleArray>::New();
            mx->SetName("marker x");
            mx->InsertNextValue(against_time_ ? it->time_s : double(it->iteration));
            auto my = vtkSmartPointer<vtkDoubleArray>::New();
            my->SetName("shown iteration");
            my->InsertNextValue(positive(it->residual));
            marker->AddColumn(mx);
            marker->AddColumn(my);
            vtkPlot* point = chart_->AddPlot(vtkChart::POINTS);
            point->SetInputData(marker, 0, 1);
            point->SetColor(0, 0, 0, 255);
            point->SetWidth(8.0);
        }
    }
    chart_->RecalculateBounds();
}

}  // namespace sandbox
