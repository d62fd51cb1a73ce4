// The text of a conformance report (conformance/report.h).
#include "conformance/report.h"

#include <sstream>

namespace rad::conformance {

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
