// The convergence view: a vtkChartXY in a vtkContextView, rendered like the other VTK
// views into a framebuffer object. The relative residual (log scale) of every run of the
// session, against iteration or against time, plus the unshot power of shooting solvers
// (dashed), a marker at the iteration the scrubber shows, and a vertical dash-dotted line at
// each refinement of the mesh (RunRecord::refinements; a refining mesher such as `adaptive`).
//
// With a reference (accuracy.h), each run's true error too, on the same log axis: the worst
// surface error (thick, the run's colour darkened) and the mean probe error (darkened,
// dashed), one point per snapshot; and a dotted grey line at twice the reference's noise,
// below which an error cannot be told from zero. The residual falls on; the error stops at
// the floor of the discretisation.
//
// In compare mode, the difference between the two pipelines (compare_reference.h): the largest
// |B_A - B_B| over elements relative to max B of the non-emitters, at each pair of matched
// snapshots (purple, thick); a pair without any difference (both B = E) has no point on the log axis.
#pragma once

#include <array>
#include <limits>
#include <vector>

#include <vtkSmartPointer.h>

#include "accuracy.h"
#include "compare_reference.h"
#include "pipeline.h"
#include "vtk_view.h"

#include <vtkChartXY.h>
#include <vtkContextView.h>

namespace sandbox {

// The chart's colours: run k's residual (the palette's k-th colour) and its error curves
// (the same colour, darkened). The study plot uses the palette for its methods.
std::array<unsigned char, 3> chartColour(std::size_t k);
std::array<unsigned char, 3> errorColour(std::size_t k);

class ConvergenceView : public VtkView {
public:
    ConvergenceView();
    ~ConvergenceView() override;
    // Replace the runs shown (rebuilds the plots).
    void setRuns(const std::vector<RunRecord>& runs);
    std::size_t runsShown() const { return runs_.size(); }
    // The shown iteration of run `run` (a marker); -1: none.
    void setMarker(std::size_t run, long iteration);
    void setAgainstTime(bool time);
    bool againstTime() const { return against_time_; }
    void setShowUnshot(bool show);
    bool showUnshot() const { return show_unshot_; }
    // The error curves, one per run of setRuns() (empty: none for that run), and twice the
    // reference's noise (NaN: no line).
    void setErrors(std::vector<std::vector<ErrorPoint>> per_run, double noise_level);
    // The difference series of compare mode (empty: none drawn).
    void setDifference(std::vector<DifferencePoint> points);
    std::size_t differencePointsDrawn() const { return difference_drawn_; }
    void setShowError(bool show);
    bool showError() const { return show_error_; }
    // The error curves drawn in the last render (for the state JSON).
    std::size_t errorCurvesDrawn() const { return error_curves_drawn_; }
    // Axis labels, titles and legend in step with the UI's font scale.
    void setFontScale(float scale);

protected:
    void prepareRender() override;

private:
    void rebuild();

    vtkSmartPointer<vtkContextView> view_;
    vtkSmartPointer<vtkChartXY> chart_;
    std::vector<RunRecord> runs_;
    std::vector<std::vector<ErrorPoint>> errors_;
    double noise_level_ = std::numeric_limits<double>::quiet_NaN();
    std::size_t error_curves_drawn_ = 0;
    std::vector<DifferencePoint> difference_;
    std::size_t difference_drawn_ = 0;
    std::size_t marker_run_ = 0;
    long marker_iteration_ = -1;
    bool against_time_ = false, show_unshot_ = true, show_error_ = true, plots_dirty_ = true;
    float font_scale_ = 0;
};

}  // namespace sandbox
