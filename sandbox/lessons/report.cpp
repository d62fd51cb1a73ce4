#include "lessons/report.h"

#include <cstdio>
#include <fstream>

#include "core/errors.h"

namespace rad::lessons {

namespace {

std::string number(double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", x);
    return text;
}

// A table cell: no line breaks, and a literal | escaped.
std::string cell(const std::string& text) {
    std::string out;
    for (char c : text) {
        if (c == '\n') out += ' ';
        else if (c == '|') out += "\\|";
        else out += c;
    }
    return out;
}

}  // namespace

void writeReport(const std::filesystem::path& file, const Lesson& lesson, const Outcome& outcome, Language language,
                 int threads_used) {
    const bool cs = language == Language::cs;
    std::ofstream out(file);
    if (!out) throw UserError(file.string() + ": cannot write the report");
    char heading[16];
    std::snprintf(heading, sizeof heading, "%02d", lesson.number);
    out << "# " << (cs ? "Lekce " : "Lesson ") << heading << ": " << lesson.title.in(language) << "\n\n";
    if (!lesson.narration.empty()) out << lesson.narration.in(language) << "\n\n";
    for (std::size_t k = 0; k < lesson.steps.size(); ++k) {
        const Step& step = lesson.steps[k];
        out << "## " << (cs ? "Krok " : "Step ") << k + 1 << "\n\n" << step.narration.in(language) << "\n\n";
        for (const Figure& f : outcome.steps[k].figures) out << "![" << f.caption << "](" << f.file << ")\n\n";
    }
    out << "## " << (cs ? "Naměřené hodnoty" : "Measured") << "\n\n";
    out << "| " << (cs ? "veličina" : "quantity") << " | " << (cs ? "měří" : "measures") << " | "
        << (cs ? "hodnota" : "value") << " |\n|---|---|---|\n";
    for (const auto& [name, is_series] : lesson.quantities) {
        std::string what, value;
        for (const Step& step : lesson.steps)
            for (const auto* list : {&step.measure, &step.derive})
                for (const Measure& m : *list)
                    if (m.name == name) what = m.text.empty() ? "`" + m.expression.text() + "`" : m.text.in(language) +
                                                                                                     " (`" + m.expression.text() + "`)";
        const auto it = outcome.values.find(name);
        if (it != outcome.values.end()) {
            for (std::size_t i = 0; i < it->second.numbers.size(); ++i) value += (i ? ", " : "") + number(it->second.numbers[i]);
        }
        out << "| `" << name << "` | " << cell(what) << " | " << value << " |\n";
    }
    out << "\n## " << (cs ? "Tvrzení" : "Claim") << "\n\n" << lesson.claim.text.in(language) << "\n\n";
    out << (cs ? "Kontrola: `" : "Check: `") << lesson.claim.check.text() << "`  \n";
    out << (cs ? "Vyhodnoceno: " : "Evaluated: ") << outcome.explanation << "  \n";
    out << "**" << (outcome.held ? (cs ? "Tvrzení platí." : "The claim held.") : (cs ? "Tvrzení neplatí." : "The claim did not hold."))
        << "**\n\n";
    char line[160];
    std::snprintf(line, sizeof line, cs ? "Lekce běžela %.1f s (%s)." : "The lesson ran in %.1f s (%s).", outcome.seconds,
                  threads_used > 0 ? (std::to_string(threads_used) + (cs ? " vlákna" : " threads")).c_str()
                                   : (cs ? "všechna jádra" : "every core"));
    out << line << " `radiosity lesson lessons/" << lesson.slug << " --lang " << code(language) << "`\n";
    out.close();
    if (!out) throw UserError(file.string() + ": write failed");
}

}  // namespace rad::lessons
