// The pipeline panel's kernel widgets, built from the registry: a combo of every kernel
// registered for a stage, and one widget per ParamSpec of the chosen kernel (integer,
// real, boolean, word with choices or free word), each with its doc as a "(?)" help
// marker. A change is committed when the widget is released (text fields: on Enter or
// leaving the field), so that a solve restarts once, not on every keystroke.
#pragma once

#include <map>
#include <string>

#include "core/params.h"

namespace sandbox {

// "(?)" that shows `text` in a tooltip.
void helpMarker(const std::string& text);

template <class Interface>
class KernelEditor {
public:
    // From a spec "NAME:key=value,..." (checked against the registry).
    void load(const std::string& spec);
    // Draws the widgets; true when the user committed a change (spec() is the new spec).
    bool draw(const char* label);
    std::string spec() const;
    const std::string& name() const { return name_; }

private:
    std::string name_;
    std::map<std::string, rad::ParamValue> values_;
    std::map<std::string, std::string> text_;  // edit buffers of free-word fields
};

}  // namespace sandbox
