// The sandbox application: one GLFW window with Dear ImGui panels and VTK views.
//
//   +-------------------+----------------------------------------------+
//   | Pipeline panel    | Scene view (A)          | Scene view (B, compare) |
//   |  scene, kernels,  +-------------------------+------------------------+
//   |  parameters, run, | Form-factor view        | Convergence view        |
//   |  status, display, |                         |                         |
//   |  export           |                         |                         |
//   +-------------------+----------------------------------------------+
//   | Iteration scrubber (linked across the pipelines)                   |
//   +------------------------------------------------------------------+
//
// The study plot (study_view.h; Pipeline panel > Study, or --study DIR) takes the
// form-factor view's place while it is shown. With a reference beside the scene
// (accuracy.h) the convergence view also shows the true error of every snapshot, the
// status the error of the one shown, and the scene view can be coloured by it.
//
// Comparing with the reference (compare_reference.h): where a pipeline runs a plug-in's kernel,
// its panel offers "Compare with the reference": compare mode, the other pipeline being the same
// but the plug-in's kernel replaced by an in-tree one of its stage (chosen in a combo). In compare
// mode the scene views can be coloured by the difference |B_A - B_B| per element, the picked
// element shows both B and their difference, and the convergence chart the largest difference
// per iteration, relative to max B of the elements that do not emit.
//
// The figure layout (--figure, a preset's "views": {"figure": true}, or the Display
// panel) puts the lecture's figure (figure_view.h) where the scene views are: pipeline A
// above pipeline B, each at the stop iterations, a tile each, drawn from the snapshot
// histories; Export also writes it as one PNG (figure.png).
//
// Lessons (lesson_panel.h; the Lessons menu of the menu bar, --lesson): the narration panel
// takes the top of a wider left column, the pipeline panel the rest; "Run this step" applies
// the step's pipeline to pipeline A (scene, kernels, its actions as run / stop at / step /
// reset / pick, the views it names opened and the one it points at framed in orange) and
// measures the step with the headless runner on the panel's worker thread.
//
// Each frame the UI polls every pipeline (status, snapshot history), picks the snapshot
// the scrubber points at, and hands it, with the mesh it holds (Snapshot::mesh: a refining
// mesher's run has several, and the scrubber crosses them), to the views; a view re-renders only when what it
// shows changed. Scripted mode (options.h) drives the same frame loop without a user.
#pragma once

#include <array>
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "accuracy.h"
#include "compare_reference.h"
#include "convergence_view.h"
#include "edit_panel.h"
#include "figure_view.h"
#include "final_gather_view.h"
#include "form_factor_view.h"
#include "kernel_editor.h"
#include "lesson_panel.h"
#include "links_panel.h"
#include "options.h"
#include "pipeline.h"
#include "plugin_watch.h"
#include "scene_view.h"
#include "study_view.h"

struct GLFWwindow;

namespace sandbox {

class App {
public:
    explicit App(Options options);
    ~App();
    // Opens the window (false: no display; a message was printed) and runs until closed
    // or, in scripted mode, until done. Returns the exit status.
    int run();

private:
    using History = std::vector<std::shared_ptr<const rad::Snapshot>>;
    // What tells that a snapshot history changed, for what is computed from it: its length and
    // its newest snapshot.
    using HistoryKey = std::pair<std::size_t, const rad::Snapshot*>;
    static HistoryKey historyKey(const History& h) { return {h.size(), h.empty() ? nullptr : h.back().get()}; }

    struct Side {
        std::unique_ptr<Pipeline> pipeline;
        std::unique_ptr<SceneView> view;
        KernelEditor<rad::Mesher> mesher;
        KernelEditor<rad::FormFactorKernel> form_factors;
        KernelEditor<rad::Solver> solver;
        History history;
        std::shared_ptr<const rad::Snapshot> shown;
        int scrub = -1;        // index into history (unlinked B, or A)
        long picked = -1;
        long steps = 1;        // the Step button's count
        float rate = 0;        // iterations per second (0: unlimited)
        std::string message;   // last error of a kernel change
        long runs_version = -1;
        // The runs of its pipeline before the last reload of a plug-in it uses: not charted, so the
        // new code's run replaces the old one's curve (and the axes fit it).
        std::size_t charted_from = 0;
        bool exposure_set = false;
        long row_element = -2, row_generation = -1;  // the F_ij row the view has
        // The mesher's error estimate of the shown snapshot (Colouring::ErrorEstimate).
        std::unique_ptr<rad::Mesher> estimator;
        std::string estimator_spec;
        std::shared_ptr<const rad::Snapshot> estimate_of;
        bool estimate_available = false;
        long history_solve = -1;        // which solve `history` belongs to (-1: unknown)
        HistoryKey history_bytes_of{0, nullptr};  // the history measured
        double history_bytes = 0;       // rad::historyBytes of it
        ErrorTracker accuracy;          // the true error of its snapshots
        bool accuracy_done = true;      // every snapshot of `history` measured
        std::chrono::steady_clock::time_point last_report{};  // the shown snapshot's error measured
        LinksPanel links;               // the picked element's links (links_panel.h)
        // "Compare with the reference": the in-tree kernel chosen for each plug-in stage (empty:
        // not a plug-in's stage, or not chosen yet; then the stage's default).
        std::array<std::string, kStages> reference;
    };

    bool openWindow();
    void closeWindow();
    void frame();
    void poll();
    void drawPipelinePanel(ImVec2 pos, ImVec2 size);
    void drawPipelineControls(Side& side);
    void drawSceneWindow(Side& side, int index, ImVec2 pos, ImVec2 size);
    void drawFormFactorWindow(ImVec2 pos, ImVec2 size);
    void drawConvergenceWindow(ImVec2 pos, ImVec2 size);
    void drawScrubber(ImVec2 pos, ImVec2 size);
    void drawStudyWindow(ImVec2 pos, ImVec2 size);
    void drawAccuracyLine(Side& side);
    void loadReference();  // the scene's reference, into every pipeline's tracker
    void updateAccuracy(Side& side);
    void loadStudy(const std::string& folder);
    void runStudyConfiguration(std::size_t run);
    void drawFigureWindow(ImVec2 pos, ImVec2 size);
    void saveFigurePng(const std::string& path);
    void openScene(const std::string& path, bool run = true);
    // Lessons.
    float drawMenuBar();  // returns its height
    void openLesson(const std::string& path);
    void applyLessonStep(std::size_t step);  // the step's pipeline, actions and views, on pipeline A
    void runLessonStep();                    // the shown step: applied and measured
    void lessonWalk();                       // --lesson-step: one frame of the walk
    void highlightIfPointedAt(const char* view);
    void setCompare(bool on);
    // Compare mode, the other pipeline being side `from`'s with its plug-in kernels replaced by
    // the references chosen (Side::reference).
    void compareWithReference(std::size_t from);
    void drawReferenceCompare(Side& side);
    // The difference between the two pipelines' shown solutions, and its series over the solves.
    void updateDifference();
    void pollPlugins();  // --plugin-dir: load new plug-ins, reload changed ones (plugin_watch.h)
    void pickElement(long id);
    // The mesh of the snapshot a side shows, else its pipeline's newest (before a solve).
    std::shared_ptr<const rad::Mesh> shownMesh(const Side& side) const;
    void updateErrorEstimate(Side& side);
    void exportAll(const std::string& dir);
    void saveViewPng(const std::string& dir, const std::string& name);
    void writeState(const std::string& path);
    // The window as FILE.png (+ writeState beside it, FILE.json); a failure becomes the script's error.
    void writeShot(const std::filesystem::path& shot, int w, int h);
    // The form-factor view is shown (the study plot takes its place while it is).
    bool formFactorsShown() const { return show_ff_ && !(show_study_ && study_.loaded()) && !show_gather_ && !lessonChartShown(); }
    // The final-gather view (final_gather_view.h) takes the form-factor view's place while shown.
    bool gatherShown() const { return show_gather_ && !(show_study_ && study_.loaded()); }
    void drawFinalGatherWindow(ImVec2 pos, ImVec2 size);
    // Scripted mode: what to do at the end of this frame (true: quit).
    bool scriptStep();
    void scrubTo(long iteration);  // scripted: the scrubber at this iteration (< 0: the newest)
    int exitStatus() const;

    Options options_;
    GLFWwindow* window_ = nullptr;
    std::shared_ptr<const rad::Scene> scene_;
    std::array<Side, 2> sides_;
    bool compare_ = false;
    std::unique_ptr<FormFactorView> ff_view_;
    std::unique_ptr<ConvergenceView> convergence_;
    DisplaySettings display_;
    bool follow_latest_ = true, link_scrubbers_ = true;
    double live_updates_per_second_ = 15;
    std::chrono::steady_clock::time_point last_live_update_{};
    std::chrono::steady_clock::time_point last_chart_update_{};
    std::vector<std::string> scene_files_;
    std::string scene_path_text_, export_dir_text_ = "sandbox-export", panel_message_, info_message_;
    float font_scale_ = 1;
    bool show_scene_ = true, show_ff_ = true, show_convergence_ = true;
    bool show_figure_ = false;
    std::unique_ptr<FigureView> figure_;
    Rect figure_rect_{0, 0, 0, 0};  // its window, as last drawn
    std::unique_ptr<FinalGatherView> gather_;
    bool show_gather_ = false;
    // A lesson step's chart of measured series (its show.chart), drawn as the headless lesson
    // draws it once the step's numbers have arrived; it takes the form-factor view's place.
    bool show_lesson_chart_ = false;
    Texture lesson_chart_;
    std::string lesson_chart_key_, lesson_chart_message_;
    Rect lesson_chart_rect_{0, 0, 0, 0};
    bool lessonChartShown() const { return show_lesson_chart_ && lessons_.isOpen() && !gatherShown() && !(show_study_ && study_.loaded()); }
    void drawLessonChartWindow(ImVec2 pos, ImVec2 size);
    // The true error and the study plot.
    SceneReference reference_;
    bool show_error_ = true;
    std::chrono::steady_clock::time_point last_reference_check_{};
    StudyPlot study_;
    bool show_study_ = false;
    std::string study_path_text_, study_message_;
    long study_loaded_run_ = -1;  // the study's run last loaded into pipeline A

    // Lessons.
    LessonPanel lessons_;
    std::string lesson_scene_;    // the scene the lesson last set on pipeline A
    std::string highlighted_;     // the view the shown step points at
    std::array<float, 4> highlight_rect_{0, 0, 0, 0};
    std::string lesson_message_;  // the last error of applying a step
    long walk_next_ = -1;         // --lesson-step: the step (0-based) the walk is at (-1: not walking)
    bool walk_waiting_ = false;
    long walk_frames_ = 0;
    struct WalkRecord {
        std::size_t step = 0;  // 1-based
        std::string narration;
        std::vector<std::string> measured;  // the names measured when it was shown
    };
    std::vector<WalkRecord> walk_;

    // The difference between the pipelines (compare mode; compare_reference.h).
    Difference difference_;
    std::array<const rad::Snapshot*, 2> difference_of_{nullptr, nullptr};
    std::vector<DifferencePoint> difference_series_;
    std::array<HistoryKey, 2> series_of_{};  // the histories it was computed from

    std::unique_ptr<PluginWatch> plugin_watch_;  // --plugin-dir
    bool reload_wait_said_ = false;
    bool waiting_for_reload_ = false;  // --wait-for-reload, this frame: the loop sleeps on events

    // Scripted mode.
    enum class Phase { Solving, Settling, Finishing, Done };
    Phase phase_ = Phase::Solving;
    bool switched_ = false, pick_applied_ = false;
    std::size_t then_edited_ = 0;  // --then-edit edits applied so far
    EditPanel edit_panel_;         // the live-edit panel (edit_panel.h)
    long settle_frames_ = 0, frame_count_ = 0;
    std::chrono::steady_clock::time_point start_time_;
    // From the App's construction (the scene loaded there) to the first frame showing the mesh.
    std::chrono::steady_clock::time_point created_ = std::chrono::steady_clock::now();
    double first_scene_frame_s_ = -1.0;
    bool screenshot_now_ = false;
    std::size_t then_scrubbed_ = 0;  // --then-scrub-to iterations scrubbed to so far
    std::string script_error_;
    // Benchmark.
    bool bench_measuring_ = false;
    std::chrono::steady_clock::time_point bench_start_;
    std::vector<double> bench_frame_s_;
    long bench_start_iteration_ = 0;
    bool bench_baseline_done_ = false;
    double bench_baseline_fps_ = 0;
    bool bench_failed_ = false;
    std::vector<long> bench_renders_;  // per view: renders when the measurement began
    long bench_renders_start_ = 0;
    std::chrono::steady_clock::time_point last_frame_time_;
};

}  // namespace sandbox
