// What a conformance check reports (conformance/solver_checks.h, mesher_checks.h): each property
// PASS, FAIL, SKIP (it does not apply to this kernel), NOT RUN (it could not be judged: the run
// it needs threw) or INCONCLUSIVE (its bound is wider than the value it bounds, so it tells
// nothing), with the numbers measured against what was allowed and one sentence on what the
// property means and what usually breaks it. Only PASS and SKIP make a kernel pass.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace rad::conformance {

enum class Outcome { Pass, Fail, Skip, NotRun, Inconclusive };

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
    // Every property passed or does not apply (a property not run or inconclusive did not pass).
    bool passed() const {
        for (const PropertyResult& p : properties)
            if (p.outcome != Outcome::Pass && p.outcome != Outcome::Skip) return false;
        return true;
    }
    const PropertyResult* find(const std::string& name) const {
        for (const PropertyResult& p : properties)
            if (p.name == name) return &p;
        return nullptr;
    }
    // Recording what a check measured for property `index`: the first failure is kept; a note
    // adds to a passing property's numbers; a skip says why the property does not apply; not run
    // says why it could not be judged (kept unless it already failed); inconclusive gives the
    // numbers of a bound too wide to tell (kept unless it failed or was not run).
    void fail(std::size_t index, const std::string& numbers);
    void note(std::size_t index, const std::string& numbers);
    void skip(std::size_t index, const std::string& why);
    void notRun(std::size_t index, const std::string& why);
    void inconclusive(std::size_t index, const std::string& numbers);
    // Every property still PASS with no numbers (nothing judged it) becomes NOT RUN for `why`:
    // a check calls it where it stops early, so that no PASS is printed for what never ran.
    void notRunUnjudged(const std::string& why);
};

// printf-style text for a property's numbers (at most 511 characters).
std::string format(const char* text, ...) __attribute__((format(printf, 1, 2)));

// What an inconclusive property's numbers begin with.
inline constexpr const char* kInconclusive = "inconclusive: the residual is too large to tell";

// The report as `radiosity check` prints it: one block per property, then a summary line
// counting each outcome.
std::string formatReport(const CheckReport& report);

}  // namespace rad::conformance
