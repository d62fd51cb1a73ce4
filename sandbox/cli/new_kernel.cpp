// `radiosity new-kernel STAGE NAME [--dir DIR]` (new_kernel.h): the starters, one per stage.
#include "cli/new_kernel.h"

#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "core/errors.h"

namespace fs = std::filesystem;

namespace rad::cli {
namespace {

// ---------------------------------------------------------------------------------------
// The starters. @NAME@ is the kernel's name, @CLASS@ its class (the name in CamelCase). The
// class is in an anonymous namespace: a plug-in's own symbols must not meet the program's
// (the program exports its symbols so that the plug-in shares its registries).

const char* kSolverStarter = R"TPL(// @NAME@: Jacobi iteration, gathering with the previous sweep's values (lecture, section 6).
//
//   B_i^(k+1) = E_i + rho_i * sum_j F_ij B_j^(k)      for every element i
//
// Parameters: tolerance (the driver stops when the residual is below it), max_iterations.
// Converges because the spectral radius of diag(rho) F is at most max rho < 1; needs about
// ln(tol) / ln(rho) sweeps. Reference: Cohen & Wallace, Radiosity and Realistic Image Synthesis,
// section 5.3; the sandbox's own `jacobi` (kernels/solvers/jacobi.cpp).
//
// The lines you write are marked TODO. Build and check (README.md):
//   cmake --build build && radiosity --plugin build/@NAME@.so check solver:@NAME@
#include <span>
#include <vector>

#include "core/plugin.h"
#include "solvers/solver_support.h"

RAD_PLUGIN()  // the plug-in interface version this file is compiled against

namespace {

using namespace rad;

class @CLASS@ final : public Solver {
public:
    // A gathering solver reads every row of F: the driver computes them all before the solve.
    static constexpr SolverTraits kTraits{.form_factors = FormFactorAccess::AllRows};
    explicit @CLASS@(const Params& params) { (void)params; }

    // Iteration 0: B = E, and its residual.
    void init(RadiositySystem& system, SolverState& state) override {
        state.radiosity.clear();
        for (std::size_t i = 0; i < system.size(); ++i) state.radiosity.push_back(system.emission(i));
        computeResidual(system, state);                          // r = E + rho F B - B
        state.residual_norm = relativeNorm(system, state.residual);
    }

    // One sweep: every element gathers from the values of the previous sweep.
    void step(RadiositySystem& system, SolverState& state) override {
        FormFactorMatrix& F = system.formFactors();
        const std::size_t n = system.size();
        const std::vector<Rgb> previous = state.radiosity;       // B^(k)
        for (std::size_t i = 0; i < n; ++i) {
            const std::span<const double> row = F.row(i);        // row[j] = F_ij
            Rgb gathered(0.0);
            // TODO 1: gathered = sum_j F_ij B_j^(k), over every element j (row[j], previous[j]).
            // TODO 2: B_i^(k+1) = E_i + rho_i gathered (system.emission(i), system.reflectance(i)).
            state.radiosity[i] = previous[i];  // TODO: replace this line by yours
            (void)row, (void)gathered;
        }
        computeResidual(system, state);                          // r = E + rho F B - B, for the driver
        state.residual_norm = relativeNorm(system, state.residual);
    }
};

// The parameters, as data: the command line, scene files and the sandbox are built from them.
std::vector<ParamSpec> parameters() {
    return {ParamSpec::real("tolerance", 1e-6, 0.0, 1.0, "stop when the relative residual is below this"),
            ParamSpec::integer("max_iterations", 100000, 1, 1000000000, "stop after this many sweeps")};
}

}  // namespace

RAD_REGISTER_SOLVER(@CLASS@, "@NAME@", "a student's Jacobi: B^(k+1) = E + rho F B^(k)", parameters())
)TPL";

const char* kMesherStarter = R"TPL(// @NAME@: a mesher, the polygons of the scene cut into elements (lecture, section 3).
//
// Parameters: max_edge (the longest element edge wanted, scene units).
// Reference: the sandbox's `uniform` (kernels/meshers/uniform.cpp): a conforming grid per polygon.
//
// As written it makes one element per polygon (the `none` mesher). The lines you write are
// marked TODO. Build and check (README.md):
//   cmake --build build && radiosity --plugin build/@NAME@.so check mesher:@NAME@
#include <vector>

#include "core/plugin.h"
#include "meshers/mesh_builder.h"

RAD_PLUGIN()  // the plug-in interface version this file is compiled against

namespace {

using namespace rad;

class @CLASS@ final : public Mesher {
public:
    explicit @CLASS@(const Params& params) : max_edge_(params.real("max_edge")) {}

    Mesh build(const Scene& scene, const RunContext& context) override {
        MeshBuilder builder(scene);  // welds points within a surface, fills area, normal, rho, E
        for (std::size_t p = 0; p < scene.polygons.size(); ++p) {
            context.throwIfCancelled();
            // TODO: cut polygon p into pieces whose edges are at most max_edge_ long, and add
            // each piece as an element (its corners counter-clockwise, as the polygon's).
            std::vector<int> ids;
            for (const Vec3& v : scene.polygons[p].vertices) ids.push_back(builder.point(int(p), v));
            builder.element(ids, int(p));
        }
        return builder.finish();
    }

private:
    double max_edge_;
};

std::vector<ParamSpec> parameters() {
    return {ParamSpec::real("max_edge", 0.25, 1e-6, 1e6, "longest element edge, scene units")};
}

}  // namespace

RAD_REGISTER_MESHER(@CLASS@, "@NAME@", "a student's mesher", parameters())
)TPL";

const char* kFormFactorStarter = R"TPL(// @NAME@: form factors F_ij, the fraction of the power leaving element i that reaches j
// (lecture, section 4).
//
//   F_ij ~ cos(theta_i) cos(theta_j) A_j / (pi r^2)      (point to point, centroid to centroid)
//
// Parameters: none yet. Reference: the sandbox's `exact` (kernels/formfactors/exact.cpp).
// Assumes nothing blocks a pair (accountsForOcclusion() is false).
//
// As written every row is zero. The lines you write are marked TODO. Build and check (README.md):
//   cmake --build build && radiosity --plugin build/@NAME@.so check form-factors:@NAME@
#include <cmath>
#include <numbers>
#include <span>
#include <vector>

#include "core/plugin.h"
#include "core/stages.h"

RAD_PLUGIN()  // the plug-in interface version this file is compiled against

namespace {

using namespace rad;

class @CLASS@ final : public FormFactorKernel {
public:
    explicit @CLASS@(const Params& params) { (void)params; }

    void prepare(const Mesh& mesh, const RunContext& context) override {
        (void)context;
        mesh_ = &mesh;
    }

    // Row i: row[j] = F_ij (row arrives zeroed). Rows are computed in parallel.
    void computeRow(std::size_t i, std::span<double> row, const RunContext& context) const override {
        (void)context;
        const Element& from = mesh_->elements[i];
        for (std::size_t j = 0; j < row.size(); ++j) {
            if (j == i) continue;  // a planar element does not see itself
            const Element& to = mesh_->elements[j];
            // TODO: row[j] = cos(theta_i) cos(theta_j) A_j / (pi r^2), with r the vector from
            // from.centroid to to.centroid, the cosines against from.normal and -to.normal, and 0
            // where either cosine is not positive (the elements face away).
            (void)from, (void)to;
        }
    }

    bool accountsForOcclusion() const override { return false; }

private:
    const Mesh* mesh_ = nullptr;
};

}  // namespace

RAD_REGISTER_FORM_FACTORS(@CLASS@, "@NAME@", "a student's form factors", std::vector<rad::ParamSpec>{})
)TPL";

const char* kDisplayStarter = R"TPL(// @NAME@: a display kernel, the radiosity seen at a point reconstructed from one value per
// element (lecture, section 7).
//
// Parameters: none yet. Reference: the sandbox's `gouraud` (kernels/display/gouraud.cpp).
//
// As written it is flat (B(x) = B_i of the element holding x), which passes the check; the lines
// you write are marked TODO and must keep it passing. Build and check (README.md):
//   cmake --build build && radiosity --plugin build/@NAME@.so check display:@NAME@
// and see it: radiosity --plugin build/@NAME@.so render SOLVE_OUT --display @NAME@
#include <vector>

#include "core/display.h"
#include "core/plugin.h"

RAD_PLUGIN()  // the plug-in interface version this file is compiled against

namespace {

using namespace rad;

class @CLASS@ final : public Display {
public:
    explicit @CLASS@(const Params& params) { (void)params; }

    void prepare(const Mesh& mesh, const std::vector<Rgb>& radiosity, const RunContext& context) override {
        (void)context;
        mesh_ = &mesh;
        radiosity_ = &radiosity;
        // TODO: what radiosityAt() needs, e.g. the area-weighted mean of B at each vertex.
    }

    Rgb radiosityAt(long element, const Vec3& point, std::uint64_t sample_key) const override {
        (void)point, (void)sample_key;
        // TODO: interpolate inside the element instead of returning its value.
        return (*radiosity_)[std::size_t(element)];  // B(x) = B_i
    }

private:
    const Mesh* mesh_ = nullptr;
    const std::vector<Rgb>* radiosity_ = nullptr;
};

}  // namespace

RAD_REGISTER_DISPLAY(@CLASS@, "@NAME@", "a student's display", std::vector<rad::ParamSpec>{})
)TPL";

const char* kCMakeLists = R"TPL(# @NAME@: a radiosity kernel built as a plug-in (`radiosity new-kernel`).
#   cmake -S . -B build -Dradiosity_DIR=<radiosity's build folder, or PREFIX/lib/cmake/radiosity>
#   cmake --build build          # makes build/@NAME@.so
cmake_minimum_required(VERSION 3.25)
project(@NAME@ LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
find_package(radiosity REQUIRED)
radiosity_add_plugin(@NAME@ @NAME@.cpp)
)TPL";

const char* kReadme = R"TPL(# @NAME@

A @STAGE@ kernel for the radiosity sandbox, built outside its tree as a plug-in.
`@NAME@.cpp` is the kernel: the lines you write are marked `TODO`; the rest compiles and runs.

Build it (the first command once, the second after every edit; `-Dradiosity_DIR` is the
project's build folder, or an install's `lib/cmake/radiosity`):

    cmake -S @DIR@ -B @DIR@/build -Dradiosity_DIR=@PACKAGE@
    cmake --build @DIR@/build

Check it (each property is printed as PASS or FAIL with its numbers and what it means):

    @RADIOSITY@ --plugin @DIR@/build/@NAME@.so @RUN@

The same `--plugin` works with every subcommand (`solve`, `render`, `kernels`, `info`, `study`, ...).
)TPL";

std::string replaceAll(std::string text, const std::string& key, const std::string& value) {
    for (std::size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + value.size()))
        text.replace(at, key.size(), value);
    return text;
}

std::string className(const std::string& name) {
    std::string out;
    bool upper = true;
    for (char c : name) {
        if (c == '_') {
            upper = true;
            continue;
        }
        out += upper ? char(std::toupper(static_cast<unsigned char>(c))) : c;
        upper = false;
    }
    return out + "Kernel";  // never the name of a class of the program
}

// This program's build folder or install prefix, for the README's -Dradiosity_DIR.
std::pair<std::string, std::string> whereAmI() {
    std::error_code error;
    const fs::path exe = fs::read_symlink("/proc/self/exe", error);
    if (error) return {"<radiosity build folder>", "radiosity"};
    const fs::path prefix = exe.parent_path().parent_path();  // bin/..
    if (fs::exists(prefix / "radiosityConfig.cmake")) return {prefix.string(), exe.string()};
    if (fs::exists(prefix / "lib/cmake/radiosity/radiosityConfig.cmake"))
        return {(prefix / "lib/cmake/radiosity").string(), exe.string()};
    return {"<radiosity build folder>", exe.string()};
}

void write(const fs::path& file, const std::string& text) {
    std::ofstream out(file);
    out << text;
    out.close();
    if (!out) throw UserError(file.string() + ": cannot write");
}

}  // namespace

void addNewKernelOptions(CLI::App& command, NewKernelOptions& options) {
    command.add_option("stage", options.stage, "solver, mesher, form-factors or display")->required();
    command.add_option("name", options.name, "the kernel's name: lower case letters, digits and _, e.g. my_jacobi")
        ->required();
    command.add_option("--dir", options.dir, "the folder to write (default ./NAME; must not exist or be empty)");
}

int runNewKernelCommand(const NewKernelOptions& options) {
    std::string stage = options.stage;
    if (stage == "form_factors") stage = "form-factors";
    const char* starter = stage == "solver"         ? kSolverStarter
                          : stage == "mesher"       ? kMesherStarter
                          : stage == "form-factors" ? kFormFactorStarter
                          : stage == "display"      ? kDisplayStarter
                                                    : nullptr;
    if (!starter)
        throw UserError("new-kernel: unknown stage '" + options.stage + "'; valid stages: solver, mesher, form-factors, display");
    const std::string& name = options.name;
    bool valid = !name.empty() && name.size() <= 64 && std::islower(static_cast<unsigned char>(name[0]));
    for (char c : name) valid = valid && (std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_');
    if (!valid)
        throw UserError("new-kernel: '" + name + "' is not a kernel name (lower case letters, digits and _, starting with "
                        "a letter, e.g. my_jacobi)");
    const fs::path dir = options.dir.empty() ? fs::path(name) : fs::path(options.dir);
    std::error_code error;
    if (fs::exists(dir, error)) {
        if (!fs::is_directory(dir, error)) throw UserError(dir.string() + ": exists and is not a folder (--dir names a folder)");
        if (!fs::is_empty(dir, error)) throw UserError(dir.string() + ": exists and is not empty (choose another --dir)");
    } else if (!fs::create_directories(dir, error) || error) {
        throw UserError(dir.string() + ": cannot create (" + error.message() + ")");
    }
    const auto installation = whereAmI();
    const std::string& package = installation.first;
    const std::string& radiosity = installation.second;
    const std::string run = "check " + stage + ":" + name;  // radiosity check STAGE:NAME, every stage
    auto fill = [&](std::string text) {
        text = replaceAll(text, "@NAME@", name);
        text = replaceAll(text, "@CLASS@", className(name));
        text = replaceAll(text, "@STAGE@", stage);
        text = replaceAll(text, "@DIR@", dir.string());
        text = replaceAll(text, "@PACKAGE@", package);
        text = replaceAll(text, "@RADIOSITY@", radiosity);
        text = replaceAll(text, "@RUN@", run);
        return text;
    };
    write(dir / (name + ".cpp"), fill(starter));
    write(dir / "CMakeLists.txt", fill(kCMakeLists));
    write(dir / "README.md", fill(kReadme));
    std::cout << "wrote " << (dir / (name + ".cpp")).string() << ", CMakeLists.txt and README.md; build and check it with:\n"
              << "  cmake -S " << dir.string() << " -B " << (dir / "build").string() << " -Dradiosity_DIR=" << package
              << " && cmake --build " << (dir / "build").string() << "\n"
              << "  " << radiosity << " --plugin " << (dir / "build" / (name + ".so")).string() << " " << run << "\n";
    return 0;
}

}  // namespace rad::cli
