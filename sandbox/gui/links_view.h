// The links of the picked element drawn in the scene view (hierarchical radiosity, issue 11):
// a line from the picked element's centroid to the centroid of every node it gathers from, and
// that node's outline, both in the colour of the node's level in its quadtree (levelColour: the
// legend of the links panel uses the same colours). Lifted a little off the surfaces, like the
// pick's outline, so that the depth test keeps them. VTK only (one actor, per-cell colours);
// the links come from rad::Driver::interactions through links_panel.h.
#pragma once

#include <array>
#include <vector>

#include <vtkSmartPointer.h>

#include "core/driver.h"

class vtkActor;
class vtkPolyData;
class vtkRenderer;

namespace sandbox {

// The colour of quadtree level `level` (0: a root, an element of the input mesh), RGB in [0, 1].
std::array<double, 3> levelColour(int level);

// A polygon's centroid (the mean of its vertices) and its unit normal (Newell's method).
rad::Vec3 polygonCentroid(const std::vector<rad::Vec3>& polygon);
rad::Vec3 polygonNormal(const std::vector<rad::Vec3>& polygon);

class LinksOverlay {
public:
    LinksOverlay();
    ~LinksOverlay();
    void attach(vtkRenderer* renderer);
    // The links of element `picked` of `mesh`; none (hidden) when `links` is empty.
    void set(const rad::Mesh* mesh, long picked, const std::vector<rad::Interaction>& links);
    void clear();
    bool shown() const { return shown_; }

private:
    vtkSmartPointer<vtkPolyData> poly_;
    vtkSmartPointer<vtkActor> actor_;
    bool shown_ = false;
};

}  // namespace sandbox
