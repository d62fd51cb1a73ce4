// The links panel (issue 11, point 2): the links through which the picked element gathers, for
// a method with links (`--solver hierarchical`: rad::Driver::interactions, its leaf's links and
// its ancestors'), counted per level of the linked node, with the level colours the scene view
// draws them in (links_view.h) as the legend, and the sum of their form factors (about 1 in a
// closed room: between them the links see the whole scene once).
//
// The solution of such a method lives on the solver's own leaves (Snapshot::mesh), and the
// element indices are those of the latest snapshot's mesh: the links are asked for only when the
// snapshot shown holds that mesh (scrubbed back to an older one, the panel says so), and only
// between two steps of the solver (Pipeline::interactions). They are asked again when the pick
// or the snapshot shown changes (a running solve refines its links).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline.h"
#include "scene_view.h"

namespace sandbox {

class LinksPanel {
public:
    // Once a frame, after the scene view got its mesh and snapshot: fetch the links when needed
    // and hand them to the view.
    void update(const Pipeline& pipeline, long picked, const std::shared_ptr<const rad::Snapshot>& shown,
                SceneView& view);
    // The panel's lines (inside the pipeline panel); nothing while no element is picked.
    void draw() const;
    // For the scripted mode's state JSON: element, links, per level, sum of F, why none.
    nlohmann::json state() const;

    struct Level {
        std::size_t links = 0;
        std::size_t at_ancestors = 0;  // held by an ancestor of the element, not by the element itself
        double form_factor = 0;        // the sum of their F
    };

private:
    void summarise();

    long picked_ = -1;
    const rad::Snapshot* snapshot_ = nullptr;
    std::shared_ptr<const rad::Mesh> mesh_;
    bool answered_ = false;
    std::string waiting_;  // why there is no answer yet
    std::vector<rad::Interaction> links_;
    std::map<int, Level> levels_;  // by the linked node's level
    int own_level_ = 0;            // the element's level in its quadtree
    double form_factor_sum_ = 0;
};

}  // namespace sandbox
