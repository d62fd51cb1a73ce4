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
    int passed = 0, failed = 0, skipped = 0;
    for (const PropertyResult& p : report.properties) {
        const char* tag = p.outcome == Outcome::Pass ? "PASS" : p.outcome == Outcome::Fail ? "FAIL" : "SKIP";
        (p.outcome == Outcome::Pass ? passed : p.outcome == Outcome::Fail ? failed : skipped)++;
        out << tag << "  " << p.name << ": " << p.numbers << "\n      " << p.meaning << "\n";
    }
    out << report.stage << ":" << report.spec << ": " << passed << " passed, " << failed << " failed";
    if (skipped) out << ", " << skipped << " skipped";
    out << "\n";
    return out.str();
}

}  // namespace rad::conformance
