// The study plot: what accuracy costs in time, from a folder that `radiosity study` wrote
// (sandbox/cli/study.h). Each run of study.csv is a point, worst surface error (log) against
// wall time (log), coloured by method (the convergence chart's palette); the Pareto front
// (the runs that no other run beats in both time and error) is a line; a dotted line marks
// twice the reference's noise. Drawn with ImGui's draw list: hovering a point shows its
// configuration, clicking it hands the configuration back (the app loads it into pipeline A
// and runs it).
#pragma once

#include <array>
#include <string>
#include <vector>

#include <imgui.h>

#include "vtk_view.h"

namespace sandbox {

// One run of study.csv.
struct StudyRun {
    std::string status;  // ok, failed, timeout
    std::string method;  // "hemicube + southwell"
    std::string mesher, form_factors, solver;  // full kernel specs
    std::string seed, worst_surface, message;
    long elements = 0;
    double wall_s = 0, surface_max = 0, probe_l1 = 0, noise_surface_max = 0;
    bool plotted = false;  // status ok and both values positive (a log axis)
};

class StudyPlot {
public:
    // Reads FOLDER/study.csv (or a path to the csv itself); throws rad::UserError naming the
    // file when there is none or it holds no run.
    void load(const std::string& folder);
    bool loaded() const { return !runs_.empty(); }
    const std::string& folder() const { return folder_; }
    const std::vector<StudyRun>& runs() const { return runs_; }
    const std::vector<std::string>& methods() const { return methods_; }
    std::size_t methodOf(std::size_t run) const { return method_index_[run]; }
    // Runs on the Pareto front, fastest first.
    const std::vector<std::size_t>& front() const { return front_; }
    // Twice the largest reference noise of the runs (0: unknown).
    double noiseLevel() const { return noise_level_; }

    // Draws the plot into the current ImGui window, filling `size`. Returns the run clicked
    // (-1: none). `loaded_run` is outlined (the configuration in pipeline A).
    long draw(ImVec2 size, long loaded_run);
    // Where the plot was drawn, in window pixels (x0, y0, x1, y1), and each plotted run's
    // point (window pixels) with its colour: for the state JSON of the gui tests.
    const Rect& rect() const { return rect_; }
    struct DrawnPoint {
        std::size_t run;
        float x, y;
        std::array<unsigned char, 3> colour;
    };
    const std::vector<DrawnPoint>& drawnPoints() const { return drawn_; }

private:
    std::string folder_;
    std::vector<StudyRun> runs_;
    std::vector<std::string> methods_;
    std::vector<std::size_t> method_index_;
    std::vector<std::size_t> front_;
    double noise_level_ = 0;
    Rect rect_{0, 0, 0, 0};
    std::vector<DrawnPoint> drawn_;
};

}  // namespace sandbox
