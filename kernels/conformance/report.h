// What a conformance check reports (conformance/solver_checks.h, mesher_checks.h): each property
// PASS, FAIL or SKIP, with the numbers measured against what was allowed and one sentence on what
// the property means and what usually breaks it.
#pragma once

#include <cstddef>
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
    // Recording what a check measured for property `index`: the first failure is kept; a note
    // adds to a passing property's numbers; a skip says why the property was not judged.
    void fail(std::size_t index, const std::string& numbers);
    void note(std::size_t index, const std::string& numbers);
    void skip(std::size_t index, const std::string& why);
};

// printf-style text for a property's numbers (at most 511 characters).
std::string format(const char* text, ...) __attribute__((format(printf, 1, 2)));

// The report as `radiosity check` prints it: one block per property, then a summary line.
std::string formatReport(const CheckReport& report);

}  // namespace rad::conformance
