// `radiosity check STAGE:NAME[:params]` (check_command.h).
#include "cli/check_command.h"

#include <iostream>

#include "cli/progress.h"
#include "conformance/display_checks.h"
#include "conformance/form_factor_checks.h"
#include "conformance/mesher_checks.h"
#include "conformance/solver_checks.h"
#include "core/display.h"
#include "core/errors.h"
#include "core/plugin.h"
#include "core/stages.h"

namespace rad::cli {

void addCheckOptions(CLI::App& command, CheckCommandOptions& options) {
    command.add_option("kernel", options.kernel, "STAGE:NAME[:key=value,...], e.g. solver:my_jacobi or solver:jacobi:step=row; stages: solver, mesher, form-factors, display")
        ->required();
    command.add_option("--seed", options.seed, "seed of the random kernels");
    command.add_flag("--quiet", options.quiet, "no progress on stderr");
    command.footer("Load a student's kernel with --plugin FILE.so (before or after `check`).");
}

namespace {

// The report as the command prints it, naming the plug-in the kernel came from; the exit status.
template <class Interface>
int printReport(const char* what, const std::string& name, const conformance::CheckReport& report) {
    std::cout << "checking " << what << " " << report.spec;
    if (const LoadedPlugin* plugin = pluginOf(Interface::kStage, name)) std::cout << " (plug-in " << plugin->file << ")";
    std::cout << "\n" << conformance::formatReport(report);
    return report.passed() ? 0 : 1;
}

}  // namespace

int runCheckCommand(const CheckCommandOptions& options) {
    const std::size_t colon = options.kernel.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == options.kernel.size())
        throw UserError("check: '" + options.kernel + "' is not STAGE:NAME (e.g. solver:my_jacobi)");
    const std::string stage = options.kernel.substr(0, colon), spec = options.kernel.substr(colon + 1);
    const std::string name = parseKernelChoice(spec).name;
    if (stage == "mesher") return printReport<Mesher>("mesher", name, conformance::checkMesher(spec));
    if (stage == "form-factors" || stage == "form_factors")
        return printReport<FormFactorKernel>("form factors", name, conformance::checkFormFactors(spec));
    if (stage == "display") return printReport<Display>("display", name, conformance::checkDisplay(spec));
    if (stage != "solver")
        throw UserError("check: unknown stage '" + stage + "'; valid stages: solver, mesher, form-factors, display");
    ProgressLine progress(options.quiet);
    conformance::CheckOptions check;
    check.seed = options.seed;
    check.progress = [&](const std::string& what, double fraction) { progress("check: " + what, fraction); };
    return printReport<Solver>("solver", name, conformance::checkSolver(spec, check));
}

}  // namespace rad::cli
