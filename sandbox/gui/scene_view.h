// The scene view: the mesh's elements coloured by radiosity (RGB, exposure, tone-mapped to
// [0, 1]) or by a scalar (residual, unshot, emission, reflectance, any per-element row such
// as F_ij of the picked element, or the error against the reference) with a scalar bar; flat (cell colours) or smoothed
// (vertex-averaged point colours, Gouraud); mesh edges on or off; the picked element
// outlined; the discontinuity boundaries of the mesh (Mesh::boundaries) as lines over it.
// The mesh is the one of the snapshot shown (Snapshot::mesh: a refining mesher's run has
// several), held while shown. Pipeline: vtkPolyData (points + one polygon per element) -> vtkPolyDataMapper
// -> vtkActor, with one lookup table shared by the mapper and the scalar bar.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <vtkDataArray.h>
#include <vtkSmartPointer.h>

#include "core/driver.h"
#include "links_view.h"
#include "vtk_view.h"

#include <vtkActor.h>
#include <vtkCellPicker.h>
#include <vtkLookupTable.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkScalarBarActor.h>
#include <vtkTextActor.h>

namespace sandbox {

// Error: the true error per element against the scene's reference (accuracy.h), the mean
// relative error of the reference's probes inside the element, in percent; elements that hold
// no probe are drawn grey. ErrorEstimate: the mesher's own estimate of each element's
// discretisation error (rad::Mesher::errorEstimate, e.g. adaptive's), what its refinement splits
// by; grey with a mesher that has none. Difference: in compare mode, |B_A - B_B| per element, the
// largest of the three channels (compare_reference.h); grey where the two meshes differ.
enum class Colouring { Radiosity, Residual, Unshot, Emission, Reflectance, FormFactorRow, Error, ErrorEstimate, Difference };
inline constexpr const char* kColouringNames[] = {"radiosity (RGB)", "residual |r|",         "unshot |dB|",
                                                  "emission",        "reflectance",          "form-factor row F_i*",
                                                  "error vs reference", "error estimate (mesher)",
                                                  "difference to the other pipeline |B_A - B_B|"};
enum class ToneMap { Clamp, Reinhard };

struct DisplaySettings {
    Colouring colouring = Colouring::Radiosity;
    double exposure = 1.0;        // multiplies B before tone mapping
    ToneMap tone_map = ToneMap::Clamp;
    double gamma = 2.2;
    bool smooth = false;          // Gouraud with vertex-averaged colours
    bool edges = false;
    bool log_scale = true;        // scalar colouring on a log scale
    bool boundaries = true;       // the mesh's discontinuity boundaries as lines (when it has any)
    // The display kernel the final-gather view renders (core/display.h SPEC; a lesson step's
    // "display" sets it, e.g. "final_gather:samples=32,light_samples=8").
    std::string display_kernel = "final_gather";
    bool operator==(const DisplaySettings&) const = default;
};

// B * exposure, tone-mapped and gamma-encoded, as 8-bit RGB.
std::array<unsigned char, 3> toneMapped(const rad::Rgb& b, const DisplaySettings& settings);
// A sensible exposure before anything is solved: the classical ambient estimate of the
// mean radiosity of a closed room, sum(A E) / (sum(A) (1 - mean rho)), mapped to 0.5.
double defaultExposure(const rad::Mesh& mesh);

class SceneView : public VtkView {
public:
    SceneView();
    ~SceneView() override;

    // The mesh to show (held while shown); rebuilt when it or `generation` differs from the last.
    void setMesh(std::shared_ptr<const rad::Mesh> mesh, long generation);
    // The mesh is gone (its pipeline got a new scene, and with it a new driver): show nothing
    // until setMesh() gives the new one.
    void forgetMesh();
    const rad::Mesh* mesh() const { return mesh_.get(); }
    const std::shared_ptr<const rad::Mesh>& sharedMesh() const { return mesh_; }
    void setSnapshot(std::shared_ptr<const rad::Snapshot> snapshot);
    const std::shared_ptr<const rad::Snapshot>& snapshot() const { return snapshot_; }
    void setSettings(const DisplaySettings& settings);
    const DisplaySettings& settings() const { return settings_; }
    // Values for Colouring::FormFactorRow (one per element) and its bar title.
    void setRow(std::vector<double> row, std::string title);
    // Values for Colouring::Error: the relative error per element (NaN: no probe inside it;
    // empty: no reference, everything grey).
    void setElementErrors(std::vector<double> errors);
    // Values for Colouring::ErrorEstimate, one per element of the shown mesh (empty: none).
    void setErrorEstimate(std::vector<double> estimate);
    // Values for Colouring::Difference, one per element of the shown mesh (empty: not available).
    void setDifference(std::vector<double> difference);
    void setPicked(long element);
    long picked() const { return picked_; }
    // The links element `picked` of `mesh` gathers through, drawn over the scene (links_view.h);
    // empty: none drawn.
    void setLinks(const rad::Mesh* mesh, long picked, const std::vector<rad::Interaction>& links);
    bool linksShown() const { return links_.shown(); }
    void setCaption(const std::string& caption);
    // Text size of the caption and the scalar bar (title and labels), in step with the
    // UI's font-scale setting: 1 gives 18 px captions and 15 px labels.
    void setFontScale(float scale);
    // Keep the scalar bar hidden (figure tiles: radiosity only, no room for it).
    void setBarAllowed(bool allowed);
    // Share a camera (linked compare views); the scene's camera is applied when first meshed.
    void shareCamera(vtkCamera* camera);
    vtkCamera* sharedCamera() const;
    void resetCamera();
    // The scene file's camera, applied when the first mesh arrives and by resetCamera().
    void setSceneCamera(const std::optional<rad::Camera>& camera);

    // The element under VTK display position (x, y), or -1.
    long pick(double x, double y);
    // Element centroids that are visible (the element itself is picked there and a few
    // pixels around), in display coordinates: (id, x, y). At most `limit` elements.
    struct Probe {
        long id;
        double x, y;
    };
    std::vector<Probe> probes(std::size_t limit);

protected:
    vtkCamera* camera() override;
    vtkRenderer* mainRenderer() override { return renderer_; }
    void prepareRender() override;

private:
    void recolour();
    // A scalar colouring's values replaced: recoloured when they changed and it is shown.
    void replaceValues(std::vector<double>& into, std::vector<double> values, Colouring colouring);
    void attachScalars(vtkDataArray* scalars);
    void rebuildHighlight();
    void rebuildBoundaries();

    std::shared_ptr<const rad::Mesh> mesh_;
    long generation_ = -1;
    bool camera_set_ = false;
    std::optional<rad::Camera> scene_camera_;
    std::shared_ptr<const rad::Snapshot> snapshot_;
    DisplaySettings settings_;
    std::vector<double> row_;
    std::string row_title_;
    std::vector<double> element_errors_;
    std::vector<double> error_estimate_;
    std::vector<double> difference_;
    long picked_ = -1;
    bool colours_dirty_ = true;
    float font_scale_ = 0;
    bool bar_allowed_ = true;

    vtkSmartPointer<vtkRenderer> renderer_;
    vtkSmartPointer<vtkPolyData> poly_;
    vtkSmartPointer<vtkPolyDataMapper> mapper_;
    vtkSmartPointer<vtkActor> actor_;
    vtkSmartPointer<vtkLookupTable> lut_;
    vtkSmartPointer<vtkScalarBarActor> bar_;
    vtkSmartPointer<vtkPolyData> highlight_poly_;
    vtkSmartPointer<vtkActor> highlight_;
    vtkSmartPointer<vtkPolyData> boundary_poly_;
    vtkSmartPointer<vtkActor> boundary_actor_;
    LinksOverlay links_;
    vtkSmartPointer<vtkTextActor> caption_;
    vtkSmartPointer<vtkCellPicker> picker_;
};

}  // namespace sandbox
