// The text of a conformance report (conformance/report.h).
#include "conformance/report.h"

#include <cstdarg>
#include <cstdio>
#include <sstream>

namespace rad::conformance {

void CheckReport::fail(std::size_t index, const std::string& numbers) {
    PropertyResult& r = properties.at(index);
    if (r.outcome == Outcome::Fail) return;
    r.outcome = Outcome::Fail;
    r.numbers = numbers;
}

void CheckReport::note(std::size_t index, const std::string& numbers) {
    PropertyResult& r = properties.at(index);
    if (r.outcome != Outcome::Pass) return;
    r.numbers += (r.numbers.empty() ? "" : "; ") + numbers;
}

void CheckReport::skip(std::size_t index, const std::string& why) {
    properties.at(index).outcome = Outcome::Skip;
    properties.at(index).numbers = why;
}

void CheckReport::notRun(std::size_t index, const std::string& why) {
    PropertyResult& r = properties.at(index);
    if (r.outcome == Outcome::Fail || r.outcome == Outcome::NotRun) return;
    r.outcome = Outcome::NotRun;
    r.numbers = why;
}

void CheckReport::inconclusive(std::size_t index, const std::string& numbers) {
    PropertyResult& r = properties.at(index);
    if (r.outcome == Outcome::Fail || r.outcome == Outcome::NotRun || r.outcome == Outcome::Inconclusive) return;
    r.outcome = Outcome::Inconclusive;
    r.numbers = std::string(kInconclusive) + ": " + numbers;
}

void CheckReport::notRunUnjudged(const std::string& why) {
    for (PropertyResult& p : properties)
        if (p.outcome == Outcome::Pass && p.numbers.empty()) {
            p.outcome = Outcome::NotRun;
            p.numbers = why;
        }
}

std::string format(const char* text, ...) {
    char buffer[512];
    va_list args;
    va_start(args, text);
    std::vsnprintf(buffer, sizeof buffer, text, args);
    va_end(args);
    return buffer;
}

std::string formatReport(const CheckReport& report) {
    std::ostringstream out;
    const char* tags[] = {"PASS", "FAIL", "SKIP", "NOT RUN", "INCONCLUSIVE"};  // by Outcome
    int count[5] = {};
    for (const PropertyResult& p : report.properties) {
        ++count[int(p.outcome)];
        out << tags[int(p.outcome)] << "  " << p.name << ": " << p.numbers << "\n      " << p.meaning << "\n";
    }
    out << report.stage << ":" << report.spec << ": " << count[int(Outcome::Pass)] << " passed, "
        << count[int(Outcome::Fail)] << " failed";
    if (count[int(Outcome::Inconclusive)]) out << ", " << count[int(Outcome::Inconclusive)] << " inconclusive";
    if (count[int(Outcome::NotRun)]) out << ", " << count[int(Outcome::NotRun)] << " not run";
    if (count[int(Outcome::Skip)]) out << ", " << count[int(Outcome::Skip)] << " skipped";
    out << "\n";
    return out.str();
}

}  // namespace rad::conformance
