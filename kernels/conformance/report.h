// What a conformance check reports (conformance/solver_checks.h, mesher_checks.h): each property
// PASS, FAIL or SKIP, with the numbers measured against what was allowed and one sentence on what
// the property means and what usually breaks it.
#pragma once

#include <string>
#include <vector>

namespace rad::conformance {

enum class Outcome { Pass, Fail, Skip };

struct PropertyResult {
    std::string name;     // e.g. "furnace"
    Outcome outcome = Outcome::Pass;
    std::string numbers;  // what was measured, against what was allowed
    std::string meaning;  // what the property means and what usually breaks it (one sentence)
};

struct CheckReport {
    std::string stage;  // "solver"
    std::string spec;   // the kernel as given
    std::vector<PropertyResult> properties;
    bool passed() const {
        for (const PropertyResult& p : properties)
            if (p.outcome == Outcome::Fail) return false;
        return true;
    }
    const PropertyResult* find(const std::string& name) const {
        for (const PropertyResult& p : properties)
            if (p.name == name) return &p;
        return nullptr;
    }
};

// The report as `radiosity check` prints it: one block per property, then a summary line.
std::string formatReport(const CheckReport& report);

}  // namespace rad::conformance
