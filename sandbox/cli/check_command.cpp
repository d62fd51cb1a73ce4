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

int runCheckCommand(const CheckCommandOptions& options) {
    const std::size_t colon = options.kernel.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == options.kernel.size())
        throw UserError("check: '" + options.kernel + "' is not STAGE:NAME (e.g. solver:my_jacobi)");
    const std::string stage = options.kernel.substr(0, colon), spec = options.kernel.substr(colon + 1);
    const std::string name = parseKernelChoice(spec).name;
    if (stage == "mesher") {
        const conformance::CheckReport report = conformance::checkMesher(spec);
        std::cout << "checking mesher " << spec;
        if (const LoadedPlugin* plugin = pluginOf(Mesher::kStage, name)) std::cout << " (plug-in " << plugin->file << ")";
        std::cout << "\n" << conformance::formatReport(report);
        return report.passed() ? 0 : 1;
    }
    if (stage == "form-factors" || stage == "form_factors") {
        const conformance::CheckReport report = conformance::checkFormFactors(spec);
        std::cout << "checking form factors " << spec;
        if (const LoadedPlugin* plugin = pluginOf(FormFactorKernel::kStage, name)) std::cout << " (plug-in " << plugin->file << ")";
        std::cout << "\n" << conformance::formatReport(report);
        return report.passed() ? 0 : 1;
    }
    if (stage == "display") {
        const conformance::CheckReport report = conformance::checkDisplay(spec);
        std::cout << "checking display " << spec;
        if (const LoadedPlugin* plugin = pluginOf(Display::kStage, name)) std::cout << " (plug-in " << plugin->file << ")";
        std::cout << "\n" << conformance::formatReport(report);
        return report.passed() ? 0 : 1;
    }
    if (stage != "solver")
        throw UserError("check: unknown stage '" + stage + "'; valid stages: solver, mesher, form-factors, display");
    ProgressLine progress(options.quiet);
    conformance::CheckOptions check;
    check.seed = options.seed;
    check.progress = [&](const std::string& what, double fraction) { progress("check: " + what, fraction); };
    const conformance::CheckReport report = conformance::checkSolver(spec, check);
    std::cout << "checking solver " << spec;
    if (const LoadedPlugin* plugin = pluginOf(Solver::kStage, name)) std::cout << " (plug-in " << plugin->file << ")";
    std::cout << "\n" << conformance::formatReport(report);
    return report.passed() ? 0 : 1;
}

}  // namespace rad::cli
