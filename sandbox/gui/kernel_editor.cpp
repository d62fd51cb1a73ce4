// Kernel combos and parameter widgets from the registries' ParamSpec lists.
#include "kernel_editor.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <imgui.h>
#include <imgui_stdlib.h>

#include "core/driver.h"
#include "core/plugin.h"
#include "core/stages.h"

namespace sandbox {

void helpMarker(const std::string& text) {
    ImGui::SameLine();
    ImGui::TextDisabled("(?)");
    if (ImGui::IsItemHovered()) {
        ImGui::BeginTooltip();
        ImGui::PushTextWrapPos(ImGui::GetFontSize() * 30.0f);
        ImGui::TextUnformatted(text.c_str());
        ImGui::PopTextWrapPos();
        ImGui::EndTooltip();
    }
}

template <class Interface>
void KernelEditor<Interface>::load(const std::string& spec) {
    const auto choice = rad::chooseKernel<Interface>(spec, Interface::kStage);
    name_ = choice.entry->name;
    values_ = choice.params.values();
    text_.clear();
}

template <class Interface>
std::string KernelEditor<Interface>::spec() const {
    std::string out = name_;
    const auto* entry = rad::registry<Interface>().find(name_);
    if (!entry) return out;
    bool first = true;
    for (const rad::ParamSpec& p : entry->params) {
        auto it = values_.find(p.name);
        if (it == values_.end()) continue;
        out += (first ? ":" : ",") + p.name + "=" + rad::toString(it->second);
        first = false;
    }
    return out;
}

template <class Interface>
bool KernelEditor<Interface>::draw(const char* label) {
    bool changed = false;
    ImGui::PushID(label);
    const auto& entries = rad::registry<Interface>().entries();
    const auto* current = rad::registry<Interface>().find(name_);
    if (ImGui::BeginCombo(label, name_.c_str())) {
        for (const auto& [name, entry] : entries) {
            const bool selected = name == name_;
            // A student's kernel loaded with --plugin is marked as one.
            const bool plugin = rad::pluginOf(Interface::kStage, name) != nullptr;
            if (ImGui::Selectable((name + (plugin ? " [plug-in]" : "")).c_str(), selected) && !selected) {
                name_ = name;
                values_.clear();
                for (const rad::ParamSpec& p : entry.params) values_[p.name] = p.default_value;
                text_.clear();
                changed = true;
            }
            if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", entry.summary.c_str());
            if (selected) ImGui::SetItemDefaultFocus();
        }
        ImGui::EndCombo();
    }
    if (current) helpMarker(current->summary + (name_ == Interface::kReference ? " [reference]" : ""));
    current = rad::registry<Interface>().find(name_);
    if (current) {
        ImGui::Indent();
        for (const rad::ParamSpec& p : current->params) {
            ImGui::PushID(p.name.c_str());
            rad::ParamValue& value = values_[p.name];
            if (value.index() != p.default_value.index()) value = p.default_value;
            const bool ranged = p.min <= p.max;
            ImGui::SetNextItemWidth(ImGui::GetFontSize() * 9);
            switch (p.type) {
            case rad::ParamType::Integer: {
                auto v = std::get<std::int64_t>(value);
                ImGui::InputScalar(p.name.c_str(), ImGuiDataType_S64, &v);
                // Compared as doubles, as the range is declared: an upper bound of INT64_MAX is 2^63 as a
                // double, and converting it back to int64 overflowed (the seed of 0 became INT64_MIN).
                if (ranged && double(v) < p.min) v = std::int64_t(std::ceil(p.min));
                if (ranged && double(v) > p.max) v = std::int64_t(std::floor(p.max));
                if (v != std::get<std::int64_t>(value)) value = v;
                if (ImGui::IsItemDeactivatedAfterEdit()) changed = true;
                break;
            }
            case rad::ParamType::Real: {
                double v = std::get<double>(value);
                ImGui::InputDouble(p.name.c_str(), &v, 0.0, 0.0, "%.6g");
                if (ranged) v = std::clamp(v, p.min, p.max);
                value = v;
                if (ImGui::IsItemDeactivatedAfterEdit()) changed = true;
                break;
            }
            case rad::ParamType::Boolean: {
                bool v = std::get<bool>(value);
                if (ImGui::Checkbox(p.name.c_str(), &v)) {
                    value = v;
                    changed = true;
                }
                break;
            }
            case rad::ParamType::Word: {
                const std::string v = std::get<std::string>(value);
                if (!p.choices.empty()) {
                    if (ImGui::BeginCombo(p.name.c_str(), v.c_str())) {
                        for (const std::string& c : p.choices)
                            if (ImGui::Selectable(c.c_str(), c == v) && c != v) {
                                value = c;
                                changed = true;
                            }
                        ImGui::EndCombo();
                    }
                } else {
                    auto [it, fresh] = text_.try_emplace(p.name, v);
                    ImGui::InputText(p.name.c_str(), &it->second);
                    if (ImGui::IsItemDeactivatedAfterEdit()) {
                        value = it->second;
                        changed = true;
                    }
                }
                break;
            }
            }
            helpMarker(p.doc + "\n" + rad::typeName(p.type) + ", " + rad::describeRange(p) + ", default " +
                       rad::toString(p.default_value));
            ImGui::PopID();
        }
        ImGui::Unindent();
    }
    ImGui::PopID();
    return changed;
}

template class KernelEditor<rad::Mesher>;
template class KernelEditor<rad::FormFactorKernel>;
template class KernelEditor<rad::Solver>;

}  // namespace sandbox
