// The convergence view: a vtkChartXY in a vtkContextView, rendered like the other VTK
// views into a framebuffer object. The relative residual (log scale) of every run of the
// session, against iteration or against time, plus the unshot power of shooting solvers
// (dashed), and a marker at the iteration the scrubber shows.
#pragma once

#include <vector>

#include <vtkSmartPointer.h>

#include "pipeline.h"
#include "vtk_view.h"

#include <vtkChartXY.h>
#include <vtkContextView.h>

namespace sandbox {

class ConvergenceView : public VtkView {
public:
    ConvergenceView();
    ~ConvergenceView() override;
    // Replace the runs shown (rebuilds the plots).
    void setRuns(const std::vector<RunRecord>& runs);
    // The shown iteration of run `run` (a marker); -1: none.
    void setMarker(std::size_t run, long iteration);
    void setAgainstTime(bool time);
    bool againstTime() const { return against_time_; }
    void setShowUnshot(bool show);
    bool showUnshot() const { return show_unshot_; }
    // Axis labels, titles and legend in step with the UI's font scale.
    void setFontScale(float scale);

protected:
    void prepareRender() override;

private:
    void rebuild();

    vtkSmartPointer<vtkContextView> view_;
    vtkSmartPointer<vtkChartXY> chart_;
    std::vector<RunRecord> runs_;
    std::size_t marker_run_ = 0;
    long marker_iteration_ = -1;
    bool against_time_ = false, show_unshot_ = true, plots_dirty_ = true;
    float font_scale_ = 0;
};

}  // namespace sandbox
