// `radiosity new-kernel STAGE NAME [--dir DIR]` (new_kernel.h): the starters, one per stage.
#include "cli/new_kernel.h"

#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "core/display.h"
#include "core/errors.h"
#include "core/stages.h"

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
            // >>> your lines
            // TODO 1: gathered = sum_j F_ij B_j^(k), over every element j (row[j], previous[j]).
            // TODO 2: B_i^(k+1) = E_i + rho_i gathered (system.emission(i), system.reflectance(i)).
            state.radiosity[i] = previous[i];  // TODO: replace this line by yours
            (void)row, (void)gathered;
            // <<< your lines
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
#include <algorithm>
#include <cmath>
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
            const std::vector<Vec3>& corners = scene.polygons[p].vertices;  // convex, counter-clockwise
            // >>> your lines
            // TODO: cut polygon p into pieces whose edges are at most max_edge_ long, and add
            // each piece as an element (its corners counter-clockwise, as the polygon's). One way:
            //   1. the fan: triangles (c, v_k, v_k+1), c the mean of the corners (glm: Vec3 is glm::dvec3);
            //   2. n = ceil(L / max_edge_), L the longest edge of any of them (one n for the whole
            //      polygon, so that the fan's triangles meet point to point: no T-vertices);
            //   3. each triangle (a, b, c) on the barycentric grid: the points
            //      P(s, t) = a + (b - a) s / n + (c - a) t / n for s, t >= 0, s + t <= n, and the
            //      triangles (P(s,t), P(s+1,t), P(s,t+1)) and, where s + t + 1 < n, (P(s+1,t), P(s+1,t+1), P(s,t+1));
            //   builder.point(int(p), P) gives a point's id (the same id for the same position),
            //   builder.element({id, id, id}, int(p)) adds an element.
            std::vector<int> ids;
            for (const Vec3& v : corners) ids.push_back(builder.point(int(p), v));
            builder.element(ids, int(p));
            // <<< your lines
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
// (lecture, section 4), from the point at element i's centroid c_i to the whole of element j,
// by Lambert's contour integral (Cohen & Wallace, Radiosity and Realistic Image Synthesis, 4.9):
//
//   F_ij ~ F(c_i -> polygon j) = -1/(2 pi) sum_k theta_k n_i . (R_k x R_k+1) / |R_k x R_k+1|
//
// R_k = v_k - c_i for the corners v_k of j (counter-clockwise seen from j's front), theta_k the
// angle between R_k and R_k+1, n_i the unit normal of i; 0 when the two do not face each other.
// Exact for the point c_i, so it stays finite for neighbours that share an edge, where the
// point-to-point cos cos A_j / (pi r^2) is 1/pi = 0.318 for two perpendicular unit squares
// (exact 0.200) however finely they are meshed. Element j must lie in front of i's plane (true
// where the facing test passes in the check's scenes: boxes and squares); one that straddles it
// needs clipping to i's horizon first, as rad::pointToPolygonFormFactor (core/form_factor_math.h)
// does: compare yours with it.
//
// Helpers: Vec3 is glm::dvec3 (glm::dot, glm::cross, glm::length, glm::normalize);
// mesh_->polygon(j) gives element j's corners; an Element has centroid, normal (unit) and area.
// Parameters: none. Reference: the sandbox's `exact` (kernels/formfactors/exact.cpp).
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
            const std::vector<Vec3> corners = mesh_->polygon(j);  // j's corners, counter-clockwise seen from its front
            // >>> your lines
            // TODO 1 (facing test): leave row[j] = 0 unless each centroid is in front of the other element:
            //   glm::dot(from.normal, to.centroid - from.centroid) > 0 and glm::dot(to.normal, from.centroid - to.centroid) > 0.
            // TODO 2 (Lambert): row[j] = -1/(2 pi) sum_k theta_k glm::dot(from.normal, u_k), over the corners k, with
            //   R_k = corners[k] - from.centroid, R_k+1 the next corner's (after the last: the first),
            //   u_k = glm::normalize(glm::cross(R_k, R_k+1)), theta_k = std::atan2(glm::length(glm::cross(R_k, R_k+1)),
            //   glm::dot(R_k, R_k+1)) (std::numbers::pi). The minus: seen from c_i, j's corners turn clockwise.
            (void)from, (void)to, (void)corners;
            // <<< your lines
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
        // >>> your lines (prepare)
        // TODO 1: what radiosityAt() needs, e.g. at_point_[v] = the area-weighted mean of B_i over the
        //   elements i that have point v among their mesh.elements[i].vertex_ids (mesh.points[v] is where).
        // <<< your lines
    }

    Rgb radiosityAt(long element, const Vec3& point, std::uint64_t sample_key) const override {
        (void)point, (void)sample_key;
        // >>> your lines (radiosityAt)
        // TODO 2: interpolate inside the element instead of returning its value, e.g. B(x) =
        //   sum_k w_k at_point_[v_k] / sum_k w_k over its corners v_k, w_k = 1 / |x - p_k|^2
        //   (p_k = mesh_->points[v_k]; at a corner, that corner's value): a mean of the corners', so
        //   it stays within the solution's range.
        return (*radiosity_)[std::size_t(element)];  // B(x) = B_i
        // <<< your lines
    }

private:
    const Mesh* mesh_ = nullptr;
    const std::vector<Rgb>* radiosity_ = nullptr;
    std::vector<Rgb> at_point_;  // per mesh point, for TODO 1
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

// The folder to write: refused when it is a file or a folder that is not empty; made when missing.
void makeEmptyFolder(const fs::path& dir) {
    std::error_code error;
    if (fs::exists(dir, error)) {
        if (!fs::is_directory(dir, error)) throw UserError(dir.string() + ": exists and is not a folder (--dir names a folder)");
        if (!fs::is_empty(dir, error)) throw UserError(dir.string() + ": exists and is not empty (choose another --dir)");
    } else if (!fs::create_directories(dir, error) || error) {
        throw UserError(dir.string() + ": cannot create (" + error.message() + ")");
    }
}

// Whether a kernel of `stage` is called `name` already (in the tree or a loaded plug-in).
bool nameTaken(const std::string& stage, const std::string& name) {
    if (stage == "solver") return registry<Solver>().find(name) != nullptr;
    if (stage == "mesher") return registry<Mesher>().find(name) != nullptr;
    if (stage == "form-factors") return registry<FormFactorKernel>().find(name) != nullptr;
    return registry<Display>().find(name) != nullptr;
}

// The exercises: an install's PREFIX/share/radiosity/exercises, else the source tree's.
fs::path exercisesRoot() {
    std::error_code error;
    const fs::path exe = fs::read_symlink("/proc/self/exe", error);
    if (!error && fs::is_directory(exe.parent_path().parent_path() / "share/radiosity/exercises"))
        return exe.parent_path().parent_path() / "share/radiosity/exercises";
    return fs::path(RAD_LESSONS_DIR) / "exercises";
}

const char* kExerciseReadme = R"TPL(# @NAME@

The exercise `@EXERCISE@` of the radiosity sandbox (`sheet.md`, `sheet.cs.md`), copied out of
its tree by `radiosity new-kernel --exercise @EXERCISE@`: the lines you write are between
`// >>> your lines` and `// <<< your lines` in `@NAME@.cpp`.

Build it (the first command once, the second after every edit):

    cmake -S @DIR@ -B @DIR@/build -Dradiosity_DIR=@PACKAGE@
    cmake --build @DIR@/build

Check it:

    @RADIOSITY@ --plugin @DIR@/build/@NAME@.so @RUN@
)TPL";

// `new-kernel --exercise NAME`: the exercise's files, less its reference lines, and a README.
int copyExercise(const NewKernelOptions& options) {
    if (!options.stage.empty() || !options.name.empty())
        throw UserError("new-kernel: --exercise copies an exercise; give no STAGE or NAME with it");
    const fs::path root = exercisesRoot(), from = root / options.exercise;
    const std::string kernel = "exercise_" + options.exercise;
    std::error_code error;
    if (options.exercise.find('/') != std::string::npos || !fs::is_regular_file(from / (kernel + ".cpp"), error)) {
        std::string names;
        for (const auto& entry : fs::directory_iterator(root, error))
            if (entry.is_directory()) names += (names.empty() ? "" : ", ") + entry.path().filename().string();
        throw UserError("new-kernel: no exercise '" + options.exercise + "' in " + root.string() + " (exercises: " + names + ")");
    }
    std::string stage = "solver";
    if (std::ifstream in(from / "stage"); in) in >> stage;
    const fs::path dir = options.dir.empty() ? fs::path(kernel) : fs::path(options.dir);
    makeEmptyFolder(dir);
    for (const auto& entry : fs::directory_iterator(from)) {
        if (!entry.is_regular_file() || entry.path().filename() == "reference_lines.txt") continue;  // not the answer
        fs::copy_file(entry.path(), dir / entry.path().filename(), error);
        if (error) throw UserError((dir / entry.path().filename()).string() + ": cannot write (" + error.message() + ")");
        fs::permissions(dir / entry.path().filename(), fs::perms::owner_write, fs::perm_options::add, error);  // from a read-only install
    }
    const auto [package, radiosity] = whereAmI();
    const std::string run = "check " + stage + ":" + kernel;
    std::string text = kExerciseReadme;
    for (const auto& [key, value] : {std::pair<std::string, std::string>{"@NAME@", kernel}, {"@EXERCISE@", options.exercise},
                                     {"@DIR@", dir.string()}, {"@PACKAGE@", package}, {"@RADIOSITY@", radiosity}, {"@RUN@", run}})
        text = replaceAll(text, key, value);
    write(dir / "README.md", text);
    std::cout << "copied the exercise " << options.exercise << " to " << dir.string() << " (sheet.md); build and check it with:\n"
              << "  cmake -S " << dir.string() << " -B " << (dir / "build").string() << " -Dradiosity_DIR=" << package
              << " && cmake --build " << (dir / "build").string() << "\n"
              << "  " << radiosity << " --plugin " << (dir / "build" / (kernel + ".so")).string() << " " << run << "\n";
    return 0;
}

}  // namespace

void addNewKernelOptions(CLI::App& command, NewKernelOptions& options) {
    command.add_option("stage", options.stage, "solver, mesher, form-factors or display");
    command.add_option("name", options.name, "the kernel's name: lower case letters, digits and _, e.g. my_jacobi; "
                                             "not the name of a kernel of the stage that exists");
    command.add_option("--dir", options.dir, "the folder to write (default ./NAME; must not exist or be empty)");
    command.add_option("--exercise", options.exercise,
                       "copy this exercise of lessons/exercises (jacobi, gauss_seidel, southwell, montecarlo_pairs, "
                       "hemicube_face) to --dir (default ./exercise_NAME) instead of writing a starter");
}

int runNewKernelCommand(const NewKernelOptions& options) {
    if (!options.exercise.empty()) return copyExercise(options);
    if (options.stage.empty() || options.name.empty())
        throw UserError("new-kernel: give STAGE and NAME (e.g. new-kernel solver my_jacobi), or --exercise NAME");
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
    if (nameTaken(stage, name))
        throw UserError("new-kernel: a " + stage + " kernel called '" + name + "' exists, and a plug-in that registers "
                        "it would be refused; choose another name (e.g. my_" + name + ")");
    const fs::path dir = options.dir.empty() ? fs::path(name) : fs::path(options.dir);
    makeEmptyFolder(dir);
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
