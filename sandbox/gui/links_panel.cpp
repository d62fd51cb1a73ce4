// The links panel (links_panel.h).
#include "links_panel.h"

#include <algorithm>
#include <chrono>

#include <imgui.h>

#include "links_view.h"

namespace sandbox {

void LinksPanel::update(const Pipeline& pipeline, long picked, const std::shared_ptr<const rad::Snapshot>& shown,
                        SceneView& view) {
    const std::shared_ptr<const rad::Mesh> mesh = shown ? shown->mesh : nullptr;
    if (picked != picked_ || shown.get() != snapshot_ || mesh != mesh_) {
        // A new pick, or a new snapshot (the solve went on, or the scrubber moved): ask again.
        // The lines drawn stay until the answer comes, unless the mesh changed under them.
        if (picked != picked_ || mesh != mesh_) {
            links_.clear();
            summarise();
            view.setLinks(nullptr, -1, links_);
        }
        picked_ = picked;
        snapshot_ = shown.get();
        mesh_ = mesh;
        answered_ = false;
        waiting_.clear();
    }
    if (answered_ || picked_ < 0 || !mesh_) return;
    const std::shared_ptr<const rad::Snapshot> latest = pipeline.latest();
    if (!latest || latest->mesh != mesh_) {
        waiting_ = "the snapshot shown is on an older mesh than the solver's: scrub to the newest to see its links";
        return;
    }
    std::optional<std::vector<rad::Interaction>> links =
        pipeline.interactions(std::size_t(picked_), mesh_.get(), std::chrono::milliseconds(3));
    if (!links) {
        waiting_ = "waiting for the solver to pause between two steps";
        return;
    }
    answered_ = true;
    waiting_.clear();
    links_ = std::move(*links);
    summarise();
    view.setLinks(mesh_.get(), picked_, links_);
}

void LinksPanel::summarise() {
    levels_.clear();
    own_level_ = 0;
    form_factor_sum_ = 0;
    for (const rad::Interaction& l : links_) own_level_ = std::max(own_level_, l.receiver_level);
    for (const rad::Interaction& l : links_) {
        Level& level = levels_[l.source_level];
        ++level.links;
        if (l.receiver_level < own_level_) ++level.at_ancestors;
        level.form_factor += l.form_factor;
        form_factor_sum_ += l.form_factor;
    }
}

void LinksPanel::draw() const {
    if (picked_ < 0) return;
    if (!ImGui::CollapsingHeader("Links of the picked element", ImGuiTreeNodeFlags_DefaultOpen)) return;
    if (!answered_) {
        ImGui::TextDisabled("%s", waiting_.empty() ? "no solve yet" : waiting_.c_str());
        return;
    }
    if (links_.empty()) {
        ImGui::TextDisabled("element %ld gathers through no links (this method keeps none: try --solver hierarchical)",
                            picked_);
        return;
    }
    std::size_t at_ancestors = 0;
    for (const auto& [level, l] : levels_) at_ancestors += l.at_ancestors;
    ImGui::Text("element %ld (level %d): %zu links, %zu of them held by its ancestors", picked_, own_level_,
                links_.size(), at_ancestors);
    ImGui::Text("sum of their F = %.4f", form_factor_sum_);
    ImGui::SameLine();
    ImGui::TextDisabled("(?)");
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("Between them the links of an element and of its ancestors see the scene once:\n"
                          "in a closed room their form factors add up to about 1.");
    if (ImGui::BeginTable("links per level", 4, ImGuiTableFlags_Borders | ImGuiTableFlags_SizingFixedFit)) {
        ImGui::TableSetupColumn("level of the source");
        ImGui::TableSetupColumn("links");
        ImGui::TableSetupColumn("at ancestors");
        ImGui::TableSetupColumn("sum F");
        ImGui::TableHeadersRow();
        for (const auto& [level, l] : levels_) {
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            const auto c = levelColour(level);  // the legend: the colour the scene view draws these links in
            ImGui::ColorButton("##colour", ImVec4(float(c[0]), float(c[1]), float(c[2]), 1),
                               ImGuiColorEditFlags_NoTooltip, ImVec2(ImGui::GetFontSize(), ImGui::GetFontSize()));
            ImGui::SameLine();
            ImGui::Text("%d", level);
            ImGui::TableNextColumn();
            ImGui::Text("%zu", l.links);
            ImGui::TableNextColumn();
            ImGui::Text("%zu", l.at_ancestors);
            ImGui::TableNextColumn();
            ImGui::Text("%.4f", l.form_factor);
        }
        ImGui::EndTable();
    }
}

nlohmann::json LinksPanel::state() const {
    nlohmann::json levels = nlohmann::json::array();
    for (const auto& [level, l] : levels_) {
        const auto c = levelColour(level);
        levels.push_back({{"level", level},
                          {"links", l.links},
                          {"at_ancestors", l.at_ancestors},
                          {"form_factor", l.form_factor},
                          {"colour", {int(255 * c[0] + 0.5), int(255 * c[1] + 0.5), int(255 * c[2] + 0.5)}}});
    }
    return {{"element", picked_},
            {"answered", answered_},
            {"waiting", waiting_},
            {"links", links_.size()},
            {"own_level", own_level_},
            {"form_factor_sum", form_factor_sum_},
            {"levels", levels}};
}

}  // namespace sandbox
