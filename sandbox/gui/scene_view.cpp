// The scene view: elements coloured by radiosity or a scalar, picking and highlighting.
#include "scene_view.h"

#include <algorithm>
#include <cmath>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellPicker.h>
#include <vtkDoubleArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkLookupTable.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include "io/output.h"

namespace sandbox {

std::array<unsigned char, 3> toneMapped(const rad::Rgb& b, const DisplaySettings& s) {
    std::array<unsigned char, 3> out{};
    for (int c = 0; c < 3; ++c) {
        double v = std::max(0.0, b[c] * s.exposure);
        v = s.tone_map == ToneMap::Reinhard ? v / (1.0 + v) : std::min(v, 1.0);
        v = std::pow(v, 1.0 / s.gamma);  // display encoding
        out[std::size_t(c)] = static_cast<unsigned char>(std::lround(255.0 * v));
    }
    return out;
}

double defaultExposure(const rad::Mesh& mesh) {
    double area = 0, power = 0, rho = 0;
    for (const rad::Element& e : mesh.elements) {
        area += e.area;
        power += e.area * (e.emission.r + e.emission.g + e.emission.b) / 3.0;
        rho += e.area * (e.reflectance.r + e.reflectance.g + e.reflectance.b) / 3.0;
    }
    if (area <= 0 || power <= 0) return 1.0;
    const double mean_rho = std::min(rho / area, 0.95);
    const double ambient = power / (area * (1.0 - mean_rho));  // mean B of a closed room
    return 0.5 / ambient;
}

SceneView::SceneView() {
    renderer_ = vtkSmartPointer<vtkRenderer>::New();
    renderer_->SetBackground(0.16, 0.17, 0.20);
    renderer_->SetBackgroundAlpha(1.0);  // else ImGui blends the view away
    window_->AddRenderer(renderer_);

    poly_ = vtkSmartPointer<vtkPolyData>::New();
    mapper_ = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper_->SetInputData(poly_);
    lut_ = vtkSmartPointer<vtkLookupTable>::New();
    lut_->SetHueRange(0.667, 0.0);  // blue (low) to red (high)
    lut_->SetNanColor(0.55, 0.55, 0.55, 1.0);  // no value (an element without a probe): neutral grey
    lut_->Build();
    mapper_->SetLookupTable(lut_);
    actor_ = vtkSmartPointer<vtkActor>::New();
    actor_->SetMapper(mapper_);
    actor_->GetProperty()->SetLighting(false);  // radiosity is what the eye sees: no shading
    actor_->GetProperty()->SetEdgeColor(0.1, 0.1, 0.1);
    renderer_->AddActor(actor_);

    bar_ = vtkSmartPointer<vtkScalarBarActor>::New();
    bar_->SetLookupTable(lut_);
    bar_->SetNumberOfLabels(5);
    // At the right edge, labels to the left of the bar (inside the view at any width).
    bar_->SetWidth(0.08);
    bar_->SetHeight(0.72);
    bar_->SetPosition(0.9, 0.16);
    bar_->SetTextPositionToPrecedeScalarBar();
    bar_->SetVisibility(false);
    // Fonts of the size we ask for (the default fits them to the bar: tiny labels).
    bar_->UnconstrainedFontSizeOn();
    bar_->SetLabelFormat("%.1e");
    for (vtkTextProperty* t : {bar_->GetLabelTextProperty(), bar_->GetTitleTextProperty()}) {
        t->SetColor(0.95, 0.95, 0.95);
        t->SetShadow(true);
        t->SetBold(false);
        t->SetItalic(false);
    }
    bar_->GetTitleTextProperty()->SetBold(true);
    renderer_->AddViewProp(bar_);

    highlight_poly_ = vtkSmartPointer<vtkPolyData>::New();
    auto highlight_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    highlight_mapper->SetInputData(highlight_poly_);
    highlight_ = vtkSmartPointer<vtkActor>::New();
    highlight_->SetMapper(highlight_mapper);
    highlight_->GetProperty()->SetColor(1.0, 0.85, 0.0);
    highlight_->GetProperty()->SetLineWidth(3.0);
    highlight_->GetProperty()->SetLighting(false);
    highlight_->SetVisibility(false);
    renderer_->AddActor(highlight_);

    // The discontinuity boundaries: lines on the surfaces, lifted off them (rebuildBoundaries).
    boundary_poly_ = vtkSmartPointer<vtkPolyData>::New();
    auto boundary_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    boundary_mapper->SetInputData(boundary_poly_);
    boundary_actor_ = vtkSmartPointer<vtkActor>::New();
    boundary_actor_->SetMapper(boundary_mapper);
    boundary_actor_->GetProperty()->SetColor(0.0, 0.9, 1.0);
    boundary_actor_->GetProperty()->SetLineWidth(2.0);
    boundary_actor_->GetProperty()->SetLighting(false);
    boundary_actor_->SetVisibility(false);
    renderer_->AddActor(boundary_actor_);

    links_.attach(renderer_);  // the picked element's links (hierarchical methods)

    caption_ = vtkSmartPointer<vtkTextActor>::New();
    caption_->GetTextProperty()->SetFontSize(16);
    caption_->GetTextProperty()->SetColor(0.95, 0.95, 0.95);
    // A dark box behind the text keeps it readable over a bright wall (projectors).
    caption_->GetTextProperty()->SetBackgroundColor(0.05, 0.05, 0.06);
    caption_->GetTextProperty()->SetBackgroundOpacity(0.65);
    caption_->SetPosition(8, 8);
    renderer_->AddViewProp(caption_);

    setFontScale(1.0f);

    picker_ = vtkSmartPointer<vtkCellPicker>::New();
    picker_->SetTolerance(0.0);
    picker_->PickFromListOn();
    picker_->AddPickList(actor_);
}

SceneView::~SceneView() = default;

vtkCamera* SceneView::camera() { return renderer_->GetActiveCamera(); }
void SceneView::shareCamera(vtkCamera* camera) {
    renderer_->SetActiveCamera(camera);
    camera_set_ = true;
    markDirty();
}
vtkCamera* SceneView::sharedCamera() const { return renderer_->GetActiveCamera(); }

void SceneView::setSceneCamera(const std::optional<rad::Camera>& camera) {
    scene_camera_ = camera;
    camera_set_ = false;
}

void SceneView::resetCamera() {
    vtkCamera* cam = renderer_->GetActiveCamera();
    if (scene_camera_) {
        cam->SetPosition(scene_camera_->position.x, scene_camera_->position.y, scene_camera_->position.z);
        cam->SetFocalPoint(scene_camera_->look_at.x, scene_camera_->look_at.y, scene_camera_->look_at.z);
        cam->SetViewUp(scene_camera_->up.x, scene_camera_->up.y, scene_camera_->up.z);
        cam->SetViewAngle(scene_camera_->vertical_fov_degrees);
        renderer_->ResetCameraClippingRange();
    } else if (mesh_) {
        renderer_->ResetCamera();
    }
    markDirty();
}

void SceneView::forgetMesh() {
    mesh_.reset();
    generation_ = -1;
    snapshot_.reset();
    poly_->Initialize();
    boundary_poly_->Initialize();
    boundary_actor_->SetVisibility(false);
    markDirty();
}

void SceneView::setMesh(std::shared_ptr<const rad::Mesh> shared, long generation) {
    if (!shared) return;  // keep showing the old mesh while a new one is built
    if (generation == generation_ && shared == mesh_) return;
    mesh_ = std::move(shared);
    generation_ = generation;
    const rad::Mesh* mesh = mesh_.get();
    auto points = vtkSmartPointer<vtkPoints>::New();
    points->SetDataTypeToDouble();
    points->SetNumberOfPoints(vtkIdType(mesh->points.size()));
    for (std::size_t p = 0; p < mesh->points.size(); ++p)
        points->SetPoint(vtkIdType(p), mesh->points[p].x, mesh->points[p].y, mesh->points[p].z);
    auto polys = vtkSmartPointer<vtkCellArray>::New();
    for (const rad::Element& e : mesh->elements) {
        polys->InsertNextCell(vtkIdType(e.vertex_ids.size()));
        for (int v : e.vertex_ids) polys->InsertCellPoint(v);
    }
    poly_->Initialize();
    poly_->SetPoints(points);
    poly_->SetPolys(polys);  // cell k is element k: picks map straight to element ids
    if (picked_ >= long(mesh->size())) picked_ = -1;
    if (!camera_set_) {
        camera_set_ = true;
        resetCamera();
    }
    colours_dirty_ = true;
    rebuildHighlight();
    rebuildBoundaries();
    markDirty();
}

void SceneView::rebuildBoundaries() {
    boundary_poly_->Initialize();
    if (!mesh_ || mesh_->boundaries.empty()) return;
    // Each segment lies on a receiver: lifted along the normal of an element whose plane holds
    // it, by 0.2% of the scene's size, so that the depth test keeps the line in front of its
    // surface and behind whatever occludes that surface (no z-fighting, no line through a block).
    rad::Vec3 lo = mesh_->points.front(), hi = lo;
    for (const rad::Vec3& p : mesh_->points) lo = glm::min(lo, p), hi = glm::max(hi, p);
    const double size = glm::length(hi - lo);
    const double lift = 2e-3 * size, on_plane = 1e-6 * size;
    auto points = vtkSmartPointer<vtkPoints>::New();
    points->SetDataTypeToDouble();
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    for (const auto& segment : mesh_->boundaries) {
        rad::Vec3 normal(0.0);
        for (const rad::Element& e : mesh_->elements)
            if (std::fabs(glm::dot(e.normal, segment[0] - e.centroid)) < on_plane &&
                std::fabs(glm::dot(e.normal, segment[1] - e.centroid)) < on_plane) {
                normal = e.normal;
                break;
            }
        lines->InsertNextCell(2);
        for (const rad::Vec3& p : segment) {
            const rad::Vec3 q = p + lift * normal;
            lines->InsertCellPoint(points->InsertNextPoint(q.x, q.y, q.z));
        }
    }
    boundary_poly_->SetPoints(points);
    boundary_poly_->SetLines(lines);
}

void SceneView::setSnapshot(std::shared_ptr<const rad::Snapshot> snapshot) {
    if (snapshot == snapshot_) return;
    snapshot_ = std::move(snapshot);
    colours_dirty_ = true;
    markDirty();
}

void SceneView::setSettings(const DisplaySettings& settings) {
    if (settings == settings_) return;
    settings_ = settings;
    colours_dirty_ = true;
    markDirty();
}

void SceneView::setFontScale(float scale) {
    if (scale == font_scale_) return;
    font_scale_ = scale;
    caption_->GetTextProperty()->SetFontSize(int(std::lround(18 * scale)));
    bar_->GetLabelTextProperty()->SetFontSize(int(std::lround(15 * scale)));
    bar_->GetTitleTextProperty()->SetFontSize(int(std::lround(16 * scale)));
    bar_->SetBarRatio(0.25);
    markDirty();
}

void SceneView::setBarAllowed(bool allowed) {
    if (allowed == bar_allowed_) return;
    bar_allowed_ = allowed;
    colours_dirty_ = true;
    markDirty();
}

void SceneView::setRow(std::vector<double> row, std::string title) {
    if (row == row_ && title == row_title_) return;  // same content: no re-render
    row_ = std::move(row);
    row_title_ = std::move(title);
    if (settings_.colouring == Colouring::FormFactorRow) {
        colours_dirty_ = true;
        markDirty();
    }
}

void SceneView::setElementErrors(std::vector<double> errors) {
    // NaN != NaN: compare by bits, else every frame would look like new content.
    auto same = [](const std::vector<double>& a, const std::vector<double>& b) {
        return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](double x, double y) {
                   return x == y || (std::isnan(x) && std::isnan(y));
               });
    };
    if (same(errors, element_errors_)) return;
    element_errors_ = std::move(errors);
    if (settings_.colouring == Colouring::Error) {
        colours_dirty_ = true;
        markDirty();
    }
}

void SceneView::replaceValues(std::vector<double>& into, std::vector<double> values, Colouring colouring) {
    if (values == into) return;  // same content: no re-render
    into = std::move(values);
    if (settings_.colouring == colouring) {
        colours_dirty_ = true;
        markDirty();
    }
}

void SceneView::setErrorEstimate(std::vector<double> estimate) {
    replaceValues(error_estimate_, std::move(estimate), Colouring::ErrorEstimate);
}

void SceneView::setDifference(std::vector<double> difference) {
    replaceValues(difference_, std::move(difference), Colouring::Difference);
}

void SceneView::setPicked(long element) {
    if (element == picked_) return;
    picked_ = element;
    rebuildHighlight();
    markDirty();
}

void SceneView::setLinks(const rad::Mesh* mesh, long picked, const std::vector<rad::Interaction>& links) {
    if (links.empty() && !links_.shown()) return;
    links_.set(mesh, picked, links);
    markDirty();
}

void SceneView::setCaption(const std::string& caption) {
    if (caption_->GetInput() && caption == caption_->GetInput()) return;
    caption_->SetInput(caption.c_str());
    markDirty();
}

void SceneView::rebuildHighlight() {
    if (!mesh_ || picked_ < 0 || picked_ >= long(mesh_->size())) {
        highlight_->SetVisibility(false);
        return;
    }
    const rad::Element& e = mesh_->elements[std::size_t(picked_)];
    // The outline, lifted off the surface a little so that the depth test keeps it.
    double extent = 0;
    for (int v : e.vertex_ids) extent = std::max(extent, glm::length(mesh_->points[std::size_t(v)] - e.centroid));
    const rad::Vec3 lift = e.normal * std::max(1e-4, 0.02 * extent);
    auto points = vtkSmartPointer<vtkPoints>::New();
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    lines->InsertNextCell(vtkIdType(e.vertex_ids.size() + 1));
    for (std::size_t k = 0; k <= e.vertex_ids.size(); ++k) {
        const rad::Vec3 p = mesh_->points[std::size_t(e.vertex_ids[k % e.vertex_ids.size()])] + lift;
        lines->InsertCellPoint(points->InsertNextPoint(p.x, p.y, p.z));
    }
    highlight_poly_->Initialize();
    highlight_poly_->SetPoints(points);
    highlight_poly_->SetLines(lines);
    highlight_->SetVisibility(true);
}

void SceneView::prepareRender() {
    if (colours_dirty_) recolour();
}

// One scalar per element for the scalar colourings (empty: not available).
static std::vector<double> elementScalars(const rad::Mesh& mesh, const rad::Snapshot* snapshot, Colouring colouring,
                                          const std::vector<double>& row, const std::vector<double>& errors,
                                          const std::vector<double>& estimate, const std::vector<double>& difference) {
    std::vector<double> out;
    auto channels = [](const rad::Rgb& v) { return std::fabs(v.r) + std::fabs(v.g) + std::fabs(v.b); };
    switch (colouring) {
    case Colouring::Residual:
        if (snapshot && snapshot->residual_per_element.size() == mesh.size())
            for (const rad::Rgb& r : snapshot->residual_per_element) out.push_back(channels(r));
        break;
    case Colouring::Unshot:
        if (snapshot && snapshot->unshot.size() == mesh.size())
            for (const rad::Rgb& u : snapshot->unshot) out.push_back(channels(u));
        break;
    case Colouring::Emission:
        for (const rad::Element& e : mesh.elements) out.push_back(channels(e.emission) / 3.0);
        break;
    case Colouring::Reflectance:
        for (const rad::Element& e : mesh.elements) out.push_back(channels(e.reflectance) / 3.0);
        break;
    case Colouring::FormFactorRow:
        if (row.size() == mesh.size()) out = row;
        break;
    case Colouring::Error:  // in percent; NaN stays NaN (grey)
        if (errors.size() == mesh.size())
            for (double e : errors) out.push_back(100.0 * e);
        break;
    case Colouring::ErrorEstimate:
        if (estimate.size() == mesh.size()) out = estimate;
        break;
    case Colouring::Difference:
        if (difference.size() == mesh.size()) out = difference;
        break;
    case Colouring::Radiosity:
        break;
    }
    return out;
}

// Per-vertex values (smoothed, Gouraud) or per-cell values (flat), as the settings say.
void SceneView::attachScalars(vtkDataArray* scalars) {
    if (settings_.smooth) {
        poly_->GetPointData()->SetScalars(scalars);
        mapper_->SetScalarModeToUsePointData();
    } else {
        poly_->GetCellData()->SetScalars(scalars);
        mapper_->SetScalarModeToUseCellData();
    }
}

void SceneView::recolour() {
    colours_dirty_ = false;
    if (!mesh_) return;
    const rad::Mesh& mesh = *mesh_;
    poly_->GetCellData()->SetScalars(nullptr);
    poly_->GetPointData()->SetScalars(nullptr);
    actor_->GetProperty()->SetEdgeVisibility(settings_.edges);
    actor_->GetProperty()->SetInterpolation(settings_.smooth ? VTK_GOURAUD : VTK_FLAT);
    boundary_actor_->SetVisibility(settings_.boundaries && !mesh.boundaries.empty());
    // Values of another mesh (a snapshot of before a refinement, shown a frame early) are not drawn.
    const bool same_mesh = snapshot_ && (!snapshot_->mesh || snapshot_->mesh == mesh_);
    const rad::Snapshot* snap =
        same_mesh && snapshot_->radiosity.size() == mesh.size() ? snapshot_.get() : nullptr;

    if (settings_.colouring == Colouring::Radiosity) {
        bar_->SetVisibility(false);
        // Before a solve: B = E (the emitters alone).
        std::vector<rad::Rgb> b;
        if (snap) b = snap->display_radiosity.empty() ? snap->radiosity : snap->display_radiosity;  // southwell:ambient's display
        else for (const rad::Element& e : mesh.elements) b.push_back(e.emission);
        auto colours = vtkSmartPointer<vtkUnsignedCharArray>::New();
        colours->SetNumberOfComponents(3);
        colours->SetName("radiosity");
        const std::vector<rad::Rgb> values = settings_.smooth ? rad::vertexAveraged(mesh, b) : b;
        colours->SetNumberOfTuples(vtkIdType(values.size()));
        for (std::size_t k = 0; k < values.size(); ++k) {
            const auto c = toneMapped(values[k], settings_);
            colours->SetTypedTuple(vtkIdType(k), c.data());
        }
        mapper_->SetColorModeToDirectScalars();
        attachScalars(colours);
        mapper_->ScalarVisibilityOn();
        poly_->Modified();
        return;
    }

    const bool error = settings_.colouring == Colouring::Error;
    std::vector<double> values =
        elementScalars(mesh, snap, settings_.colouring, row_, element_errors_, error_estimate_, difference_);
    const bool any = std::any_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
    if (!any) {  // not available (this solver, no reference): plain grey, no bar
        mapper_->ScalarVisibilityOff();
        actor_->GetProperty()->SetColor(0.45, 0.45, 0.45);
        bar_->SetVisibility(false);
        poly_->Modified();
        return;
    }
    double lo = 1e300, hi = 0, positive_lo = 1e300;
    for (double v : values) {
        if (!std::isfinite(v)) continue;  // an element without a probe (error colouring)
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        if (v > 0) positive_lo = std::min(positive_lo, v);
    }
    const bool log = settings_.log_scale && hi > 0;
    if (log) {
        // Six decades at most below the maximum; zeros show at the bottom of the scale.
        lo = std::max(positive_lo, hi * 1e-6);
        if (lo >= hi) lo = hi * 0.1;
        for (double& v : values) v = std::max(v, lo);
        lut_->SetScaleToLog10();
    } else {
        lut_->SetScaleToLinear();
        if (lo >= hi) hi = lo + 1.0;
    }
    lut_->SetTableRange(lo, hi);
    lut_->Build();
    auto scalars = vtkSmartPointer<vtkDoubleArray>::New();
    scalars->SetName(kColouringNames[int(settings_.colouring)]);
    std::vector<double> shown = values;
    // The error colouring is per element (the probes inside it): always flat, and the
    // elements without a probe stay grey instead of greying their neighbours' vertices.
    const bool smooth = settings_.smooth && !error;
    if (smooth) {
        std::vector<rad::Rgb> as_rgb;
        for (double v : values) as_rgb.emplace_back(v);
        shown.clear();
        for (const rad::Rgb& v : rad::vertexAveraged(mesh, as_rgb)) shown.push_back(v.r);
    }
    scalars->SetNumberOfTuples(vtkIdType(shown.size()));
    for (std::size_t k = 0; k < shown.size(); ++k) scalars->SetValue(vtkIdType(k), shown[k]);
    if (smooth) {
        attachScalars(scalars);
    } else {
        poly_->GetCellData()->SetScalars(scalars);
        mapper_->SetScalarModeToUseCellData();
        actor_->GetProperty()->SetInterpolation(VTK_FLAT);
    }
    mapper_->SetColorModeToMapScalars();
    mapper_->SetScalarRange(lo, hi);
    mapper_->UseLookupTableScalarRangeOn();
    mapper_->ScalarVisibilityOn();
    // A short title: it is centred over a narrow bar at the view's edge.
    static const char* const kShortNames[] = {"B", "|r|", "|dB|", "E", "rho", "F_ij", "error %", "e_i", "|B_A-B_B|"};
    bar_->SetTitle(kShortNames[int(settings_.colouring)]);
    bar_->SetLabelFormat(error ? "%.3g" : "%.1e");
    // The grey of the elements without a probe, named beside its swatch below the bar (the
    // bar moves left to leave that name room in the view).
    bar_->SetDrawNanAnnotation(error);
    bar_->SetNanAnnotation("no probe");
    // The difference's title (|B_A-B_B|) is wider than the bar and centred over it: the bar moves
    // left so that it is not clipped at the view's edge (a compare-mode view is narrow).
    const bool difference = settings_.colouring == Colouring::Difference;
    bar_->SetPosition(error ? 0.8 : difference ? 0.85 : 0.9, 0.16);
    bar_->SetVisibility(bar_allowed_);
    poly_->Modified();
}

long SceneView::pick(double x, double y) {
    if (!mesh_ || width() <= 1) return -1;
    window_->SetSize(width(), height());
    if (!picker_->Pick(x, y, 0.0, renderer_)) return -1;
    const vtkIdType id = picker_->GetCellId();
    return id >= 0 && id < vtkIdType(mesh_->size()) ? long(id) : -1;
}

std::vector<SceneView::Probe> SceneView::probes(std::size_t limit) {
    std::vector<Probe> out;
    if (!mesh_ || width() <= 1) return out;
    window_->SetSize(width(), height());
    const std::size_t n = mesh_->size();
    const std::size_t stride = std::max<std::size_t>(1, n / std::max<std::size_t>(limit, 1));
    for (std::size_t i = 0; i < n; i += stride) {
        const rad::Vec3& c = mesh_->elements[i].centroid;
        renderer_->SetWorldPoint(c.x, c.y, c.z, 1.0);
        renderer_->WorldToDisplay();
        double d[3];
        renderer_->GetDisplayPoint(d);
        if (d[0] < 3 || d[1] < 3 || d[0] > width() - 4 || d[1] > height() - 4 || d[2] < 0 || d[2] > 1) continue;
        bool visible = true;
        for (auto [dx, dy] : {std::pair{0, 0}, {2, 0}, {-2, 0}, {0, 2}, {0, -2}})
            visible = visible && pick(d[0] + dx, d[1] + dy) == long(i);
        if (visible) out.push_back({long(i), d[0], d[1]});
    }
    return out;
}

}  // namespace sandbox
