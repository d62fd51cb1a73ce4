// Comparing a plug-in's kernel with the reference kernels: the stages, the defaults, and the
// difference between two solutions (compare_reference.h).
#include "compare_reference.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"
#include "core/occlusion.h"
#include "core/plugin.h"
#include "core/registry.h"

namespace sandbox {

std::string kernelName(const std::string& spec) { return spec.substr(0, spec.find(':')); }

const std::string& stageSpec(const PipelineSpec& spec, int stage) {
    return stage == 0 ? spec.mesher : stage == 1 ? spec.form_factors : spec.solver;
}

namespace {

const char* stageName(int stage) {
    return stage == 0 ? rad::Mesher::kStage : stage == 1 ? rad::FormFactorKernel::kStage : rad::Solver::kStage;
}

template <class Interface>
std::vector<std::string> inTree() {
    std::vector<std::string> out;
    for (const std::string& name : rad::registry<Interface>().names())
        if (!rad::pluginOf(Interface::kStage, name)) out.push_back(name);
    return out;
}

// The larger channel of |v|.
double largest(const rad::Rgb& v) { return std::max({std::fabs(v.r), std::fabs(v.g), std::fabs(v.b)}); }

}  // namespace

std::array<bool, kStages> pluginStages(const PipelineSpec& spec) {
    std::array<bool, kStages> out{};
    for (int s = 0; s < kStages; ++s) out[std::size_t(s)] = rad::pluginOf(stageName(s), kernelName(stageSpec(spec, s))) != nullptr;
    return out;
}

std::vector<std::string> inTreeKernels(int stage) {
    return stage == 0 ? inTree<rad::Mesher>() : stage == 1 ? inTree<rad::FormFactorKernel>() : inTree<rad::Solver>();
}

std::string defaultReference(int stage, const rad::Scene& scene) {
    if (stage == 0) return rad::Mesher::kReference;  // uniform
    if (stage == 2) return rad::Solver::kReference;  // direct
    // Can a third surface block any pair of the scene's polygons? One element per polygon.
    const auto none = rad::chooseKernel<rad::Mesher>("none", "the reference form factors");
    const rad::Mesh polygons = none.entry->create(none.params)->build(scene, rad::RunContext{});
    return rad::OcclusionAnalysis(polygons).sceneLevel().possibly_blocked ? "hemicube" : rad::FormFactorKernel::kReference;
}

std::array<std::string, kStages> referenceKernels(const PipelineSpec& spec, const std::string& given,
                                                  const rad::Scene& scene, const std::string& context) {
    const std::array<bool, kStages> plugins = pluginStages(spec);
    std::array<std::string, kStages> out;
    std::string stages;
    bool used = given.empty();
    for (int s = 0; s < kStages; ++s) {
        if (!plugins[std::size_t(s)]) continue;
        stages += std::string(stages.empty() ? "" : ", ") + kStageTitles[s];
        const std::vector<std::string> in_tree = inTreeKernels(s);
        if (!given.empty() && std::find(in_tree.begin(), in_tree.end(), kernelName(given)) != in_tree.end()) {
            out[std::size_t(s)] = given;
            used = true;
        } else {
            out[std::size_t(s)] = defaultReference(s, scene);
        }
    }
    if (stages.empty())
        throw rad::UserError(context + ": pipeline A runs no plug-in's kernel (mesher " + kernelName(spec.mesher) +
                             ", form factors " + kernelName(spec.form_factors) + ", solver " + kernelName(spec.solver) +
                             "); load one with --plugin FILE.so and choose it with --solver NAME (or --mesher, "
                             "--form-factors)");
    if (!used)
        throw rad::UserError(context + " " + given + ": no in-tree kernel of that name for the plug-in's stage (" +
                             stages + ")");
    return out;
}

PipelineSpec withReference(const PipelineSpec& spec, const std::array<std::string, kStages>& reference) {
    PipelineSpec out = spec;
    if (!reference[0].empty()) out.mesher = reference[0];
    if (!reference[1].empty()) out.form_factors = reference[1];
    if (!reference[2].empty()) out.solver = reference[2];
    return out;
}

Difference differenceOf(const Solution& a, const Solution& b) {
    Difference d;
    if (!a.snapshot || !b.snapshot) {
        d.message = "no solution yet on both sides";
        return d;
    }
    d.iteration_a = a.snapshot->iteration;
    d.iteration_b = b.snapshot->iteration;
    const std::size_t n = a.snapshot->radiosity.size(), m = b.snapshot->radiosity.size();
    if (a.mesher != b.mesher || n != m || !a.mesh || !b.mesh || a.mesh->size() != n || b.mesh->size() != m) {
        d.message = "not the same mesh (A: " + std::to_string(n) + " elements, " + a.mesher + "; B: " +
                    std::to_string(m) + " elements, " + b.mesher + "): no difference per element";
        return d;
    }
    d.available = true;
    d.per_element.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const rad::Rgb& ba = a.snapshot->radiosity[i];
        const rad::Rgb& bb = b.snapshot->radiosity[i];
        const double di = largest(ba - bb);  // max over RGB of |B_A - B_B|
        d.per_element[i] = di;
        d.mean += di;
        if (di > d.max || d.max_element < 0) d.max = di, d.max_element = long(i);
        const double b_i = std::max(largest(ba), largest(bb));
        d.max_b_all = std::max(d.max_b_all, b_i);
        const bool emits = largest(a.mesh->elements[i].emission) > 0 || largest(b.mesh->elements[i].emission) > 0;
        if (!emits) d.max_b = std::max(d.max_b, b_i);
    }
    if (d.max_b == 0) d.max_b = d.max_b_all;  // every element emits (a furnace)
    if (n) d.mean /= double(n);
    return d;
}

bool isDirectSolver(const std::string& spec) {
    const auto* entry = rad::registry<rad::Solver>().find(kernelName(spec));
    return entry && entry->traits.direct;
}

std::vector<DifferencePoint> differenceSeries(const std::vector<std::shared_ptr<const rad::Snapshot>>& a,
                                              const std::vector<std::shared_ptr<const rad::Snapshot>>& b,
                                              const std::string& mesher_a, const std::string& mesher_b,
                                              bool direct_a, bool direct_b) {
    std::vector<DifferencePoint> out;
    if (a.empty() || b.empty()) return out;
    auto add = [&](const rad::Snapshot& x, const rad::Snapshot& y, const rad::Snapshot& at) {
        const Difference d = differenceOf({&x, x.mesh.get(), mesher_a}, {&y, y.mesh.get(), mesher_b});
        if (d.available) out.push_back({at.iteration, at.time_s, d.relativeMax()});
    };
    if (direct_b && !direct_a) {
        for (const auto& s : a) add(*s, *b.back(), *s);  // every snapshot of A against B's solution
    } else if (direct_a) {
        if (direct_b) add(*a.back(), *b.back(), *a.back());  // one point: the two solutions
        else for (const auto& s : b) add(*a.back(), *s, *s);
    } else {
        // Both iterative: where both have a snapshot at the same iteration (histories are ordered).
        std::size_t j = 0;
        for (const auto& s : a) {
            while (j < b.size() && b[j]->iteration < s->iteration) ++j;
            if (j < b.size() && b[j]->iteration == s->iteration) add(*s, *b[j], *s);
        }
    }
    return out;
}

}  // namespace sandbox
