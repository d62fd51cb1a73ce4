// The links overlay of the scene view (links_view.h).
#include "links_view.h"

#include <algorithm>
#include <cmath>

#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>

namespace sandbox {

std::array<double, 3> levelColour(int level) {
    // Distinct hues that read on the Cornell box's red, green and white walls: level 0 white-ish
    // blue, then magenta, orange, cyan, yellow, violet, lime, pink (then round again).
    static constexpr std::array<std::array<double, 3>, 8> palette{{{0.55, 0.75, 1.00},
                                                                  {1.00, 0.25, 0.85},
                                                                  {1.00, 0.55, 0.05},
                                                                  {0.00, 0.95, 0.95},
                                                                  {1.00, 1.00, 0.10},
                                                                  {0.60, 0.35, 1.00},
                                                                  {0.45, 1.00, 0.20},
                                                                  {1.00, 0.55, 0.60}}};
    return palette[std::size_t(std::max(level, 0)) % palette.size()];
}

rad::Vec3 polygonCentroid(const std::vector<rad::Vec3>& polygon) {
    rad::Vec3 sum(0.0);
    for (const rad::Vec3& p : polygon) sum += p;
    return polygon.empty() ? sum : sum / double(polygon.size());
}

rad::Vec3 polygonNormal(const std::vector<rad::Vec3>& polygon) {
    rad::Vec3 n(0.0);  // Newell: n = sum over edges of (y_i - y_j)(z_i + z_j), ...
    for (std::size_t k = 0; k < polygon.size(); ++k) n += glm::cross(polygon[k], polygon[(k + 1) % polygon.size()]);
    const double length = glm::length(n);
    return length > 0 ? n / length : n;
}

LinksOverlay::LinksOverlay() {
    poly_ = vtkSmartPointer<vtkPolyData>::New();
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputData(poly_);
    mapper->SetScalarModeToUseCellData();
    mapper->SetColorModeToDirectScalars();
    actor_ = vtkSmartPointer<vtkActor>::New();
    actor_->SetMapper(mapper);
    actor_->GetProperty()->SetLineWidth(2.0);
    actor_->GetProperty()->SetLighting(false);
    actor_->SetVisibility(false);
}

LinksOverlay::~LinksOverlay() = default;

void LinksOverlay::attach(vtkRenderer* renderer) { renderer->AddActor(actor_); }

void LinksOverlay::clear() {
    actor_->SetVisibility(false);
    shown_ = false;
}

void LinksOverlay::set(const rad::Mesh* mesh, long picked, const std::vector<rad::Interaction>& links) {
    if (!mesh || picked < 0 || picked >= long(mesh->size()) || links.empty()) {
        clear();
        return;
    }
    const rad::Element& receiver = mesh->elements[std::size_t(picked)];
    // Lift by a share of the receiver's size: the lines start just above the picked element.
    double extent = 0;
    for (int v : receiver.vertex_ids) extent = std::max(extent, glm::length(mesh->points[std::size_t(v)] - receiver.centroid));
    const double lift = std::max(1e-4, 0.03 * extent);
    auto points = vtkSmartPointer<vtkPoints>::New();
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    auto colours = vtkSmartPointer<vtkUnsignedCharArray>::New();
    colours->SetNumberOfComponents(3);
    colours->SetName("level");
    auto addColour = [&](int level) {
        const auto c = levelColour(level);
        colours->InsertNextTuple3(std::round(255 * c[0]), std::round(255 * c[1]), std::round(255 * c[2]));
    };
    const rad::Vec3 from = receiver.centroid + receiver.normal * lift;
    for (const rad::Interaction& link : links) {
        if (link.source.size() < 3) continue;
        const rad::Vec3 normal = polygonNormal(link.source);
        // The node's own size sets its lift (a small node near a large receiver stays flat on its wall).
        const rad::Vec3 centre = polygonCentroid(link.source);
        double node_extent = 0;
        for (const rad::Vec3& p : link.source) node_extent = std::max(node_extent, glm::length(p - centre));
        const rad::Vec3 up = normal * std::max(1e-4, 0.03 * node_extent);
        // The line from the receiver to the node.
        const rad::Vec3 to = centre + up;
        lines->InsertNextCell(2);
        lines->InsertCellPoint(points->InsertNextPoint(from.x, from.y, from.z));
        lines->InsertCellPoint(points->InsertNextPoint(to.x, to.y, to.z));
        addColour(link.source_level);
        // The node's outline.
        lines->InsertNextCell(vtkIdType(link.source.size() + 1));
        for (std::size_t k = 0; k <= link.source.size(); ++k) {
            const rad::Vec3 p = link.source[k % link.source.size()] + up;
            lines->InsertCellPoint(points->InsertNextPoint(p.x, p.y, p.z));
        }
        addColour(link.source_level);
    }
    poly_->Initialize();
    poly_->SetPoints(points);
    poly_->SetLines(lines);
    poly_->GetCellData()->SetScalars(colours);
    actor_->SetVisibility(true);
    shown_ = true;
}

}  // namespace sandbox
