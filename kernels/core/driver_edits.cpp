// Live edits of a running or finished solve (issue 11, point 5; the lecture's conclusion:
// radiosity lives on in real time, as in Lightsprint). Driver::editSurface changes a surface's
// emission or reflectance, Driver::moveSurface moves it, and the solve goes on from where it
// was instead of starting again:
//
//   shooting (traits.incremental: southwell): the unshot radiosity dB is the residual
//   r = E + rho F S - S of the shot solution S = B - dB, where a shooter k spreads its row by
//   reciprocity, (F S)_j = sum_k F_kj (A_k / A_j) S_k (southwell.cpp). An edit changes r and
//   leaves S alone, so the driver adds r' - r to dB and to B, and the shooting goes on:
//     emission of i:     r'_i - r_i = E'_i - E_i
//     reflectance of i:  r'_i - r_i = (rho'_i - rho_i) sum_k F_ki (A_k / A_i) S_k
//     move of M:         r'_j - r_j = rho_j sum_k (F'_kj - F_kj) (A_k / A_j) S_k, over the rows
//                        that changed: k in M (recomputed) for every j, and k outside M for the
//                        columns j in M (patched)
//   r' - r may be negative (an element got less light than was shot to it): dB < 0 is shot as
//   negative light, and the bookkeeping stays exact.
//   gathering (traits.warm_start: jacobi, gauss_seidel): init() again from the current B.
//   any other (direct, stochastic, hierarchical): a cold restart from B = E (beginSolve()).
//
// Superposition first, for either continuation: B = (I - rho F)^-1 E is linear in E, channel by
// channel. When the edit changes the emission of the only surface that emits, and no channel of
// it goes from 0 to light, E' = k E with k_c = E'_c / E_c, so B' = k B exactly, and the shooters'
// dB' = k dB and S' = k S keep r' = k r: the solution is scaled and its relative residual stays
// where it was (EditContinuation::Scaled, no shot). This is relighting by superposition (J.
// Dorsey, F. Sillion, D. Greenberg, "Design and simulation of opera lighting and projection
// effects", SIGGRAPH 1991) for one light; with several emitters, or a reflectance change, the
// difference is shot.
//
// A move recomputes only the form factors it touches: the moved elements' own rows F_j*, and in
// every other computed row k the moved column by reciprocity, F_kj = F_jk A_j / A_k. The rays
// and the occlusion analysis are rebuilt for the new geometry. Assumed: the moved surface
// blocks nothing between two other elements (an emitter on the ceiling); where it does, those
// pairs keep the visibility they had until the matrix is rebuilt (a new form-factor kernel).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/driver.h"
#include "core/errors.h"

namespace rad {

namespace {

using Clock = std::chrono::steady_clock;

std::string rgbText(const Rgb& v) {
    char buffer[96];
    std::snprintf(buffer, sizeof buffer, "(%g, %g, %g)", v.r, v.g, v.b);
    return buffer;
}

void checkValues(const Scene& scene, int surface, const char* what, const Rgb& value, double lo, double hi) {
    for (int c = 0; c < 3; ++c)
        if (!std::isfinite(value[c]) || value[c] < lo || value[c] > hi)
            throw UserError(scene.path + ": surface '" + scene.surfaces[std::size_t(surface)].name + "': " + what + " " +
                            rgbText(value) + " is out of range" +
                            (std::isfinite(hi) ? " [" + std::to_string(lo).substr(0, 3) + ", " + std::to_string(hi).substr(0, 3) + "]"
                                               : " (each channel finite and >= 0)"));
}

}  // namespace

const char* continuationName(EditContinuation how) {
    switch (how) {
    case EditContinuation::NotBegun: return "not begun";
    case EditContinuation::Incremental: return "incremental";
    case EditContinuation::WarmStart: return "warm start";
    case EditContinuation::Restarted: return "restarted";
    case EditContinuation::Scaled: return "scaled";
    }
    return "?";
}

int Driver::surfaceIndex(const std::string& name) const {
    std::string names;
    for (std::size_t s = 0; s < scene_->surfaces.size(); ++s) {
        if (scene_->surfaces[s].name == name) return int(s);
        names += (s ? ", " : "") + scene_->surfaces[s].name;
    }
    throw UserError(scene_->path + ": no surface '" + name + "' to edit; the surfaces: " + names);
}

void Driver::replaceSceneAndMesh(Scene scene, Mesh mesh) {
    // The services and the matrix hold references to the mesh they were built on: keep it.
    if (services_ && mesh_ && &services_->mesh() == mesh_.get()) geometry_mesh_ = mesh_;
    scene_ = std::make_shared<const Scene>(std::move(scene));
    mesh_ = std::make_shared<const Mesh>(std::move(mesh));
    effects_.reset();
}

EditContinuation Driver::editSurface(int surface, std::optional<Rgb> emission, std::optional<Rgb> reflectance) {
    const auto start = Clock::now();
    if (surface < 0 || std::size_t(surface) >= scene_->surfaces.size())
        throw UserError(scene_->path + ": no surface " + std::to_string(surface) + " to edit (the scene has " +
                        std::to_string(scene_->surfaces.size()) + ")");
    if (emission) checkValues(*scene_, surface, "emission", *emission, 0.0, INFINITY);
    if (reflectance) checkValues(*scene_, surface, "reflectance", *reflectance, 0.0, 1.0);
    mesh();
    const bool begun = solveBegunOnMesh();
    Scene scene = *scene_;
    Surface& edited = scene.surfaces[std::size_t(surface)];
    EditRecord edit;
    edit.iteration = iteration_;
    edit.what = edited.name + ":";
    if (emission) edited.emitted_radiosity = *emission, edit.what += " emission " + rgbText(*emission);
    if (reflectance) edited.reflectance = *reflectance, edit.what += " reflectance " + rgbText(*reflectance);
    Mesh mesh = *mesh_;
    if (std::size_t(surface) < mesh.surfaces.size()) mesh.surfaces[std::size_t(surface)] = edited;
    const std::size_t n = mesh.size();
    const bool incremental = begun && solver_.entry->traits.incremental && system_->matrix &&
                             state_.unshot.size() == n;
    std::vector<Rgb> change;
    if (incremental) change.assign(n, Rgb(0.0));
    std::vector<std::size_t> changed_rho;
    for (std::size_t i = 0; i < n; ++i) {
        Element& e = mesh.elements[i];
        if (e.surface != surface) continue;
        if (incremental) change[i] += edited.emitted_radiosity - e.emission;  // E'_i - E_i
        if (incremental && edited.reflectance != e.reflectance) changed_rho.push_back(i);
        e.emission = edited.emitted_radiosity;
        if (!incremental || edited.reflectance == e.reflectance) e.reflectance = edited.reflectance;
    }
    if (!changed_rho.empty()) {
        // (rho'_i - rho_i) sum_k F_ki (A_k / A_i) S_k: the light gathered at i, as the shooters k sent it.
        FormFactorMatrix& f = *system_->matrix;
        std::vector<Rgb> gathered(changed_rho.size(), Rgb(0.0));
        for (std::size_t k = 0; k < n; ++k) {
            const Rgb shot = state_.radiosity[k] - state_.unshot[k];  // S_k = B_k - dB_k
            if (shot == Rgb(0.0)) continue;
            const std::span<const double> row = f.row(k);
            for (std::size_t a = 0; a < changed_rho.size(); ++a) {
                const std::size_t i = changed_rho[a];
                gathered[a] += row[i] * (mesh.elements[k].area / mesh.elements[i].area) * shot;  // F_ki (A_k / A_i) S_k
            }
        }
        for (std::size_t a = 0; a < changed_rho.size(); ++a) {
            Element& e = mesh.elements[changed_rho[a]];
            change[changed_rho[a]] += (edited.reflectance - e.reflectance) * gathered[a];  // (rho' - rho) (F S)_i
            e.reflectance = edited.reflectance;
        }
    }
    // Superposition (above): k_c = E'_c / E_c on the only emitting surface.
    std::optional<Rgb> scale;
    if (begun && emission && !reflectance && (incremental || solver_.entry->traits.warm_start) &&
        state_.radiosity.size() == n) {
        const Rgb before = scene_->surfaces[std::size_t(surface)].emitted_radiosity;
        bool sole = true;
        for (std::size_t i = 0; i < n && sole; ++i)
            if (mesh_->elements[i].surface != surface && mesh_->elements[i].emission != Rgb(0.0)) sole = false;
        auto ratio = [](double now, double was) { return was > 0.0 ? now / was : now == 0.0 ? 1.0 : -1.0; };
        const Rgb k(ratio(emission->r, before.r), ratio(emission->g, before.g), ratio(emission->b, before.b));
        if (sole && before != Rgb(0.0) && k.r >= 0.0 && k.g >= 0.0 && k.b >= 0.0) scale = k;
    }
    replaceSceneAndMesh(std::move(scene), std::move(mesh));
    if (scale) {
        for (Rgb& b : state_.radiosity) b = b * *scale;  // B' = k B
        for (Rgb& d : state_.unshot) d = d * *scale;     // dB' = k dB, so S' = k S
        if (incremental) change.assign(n, Rgb(0.0));    // r' - r is already in dB' - dB
    }
    const EditContinuation how = continueAfterEdit(begun, change, std::move(edit), start);
    if (scale && (how == EditContinuation::Incremental || how == EditContinuation::WarmStart))
        edits_.back().how = EditContinuation::Scaled;
    return edits_.back().how;
}

EditContinuation Driver::moveSurface(int surface, const Vec3& offset) {
    const auto start = Clock::now();
    if (surface < 0 || std::size_t(surface) >= scene_->surfaces.size())
        throw UserError(scene_->path + ": no surface " + std::to_string(surface) + " to move (the scene has " +
                        std::to_string(scene_->surfaces.size()) + ")");
    if (!std::isfinite(offset.x) || !std::isfinite(offset.y) || !std::isfinite(offset.z))
        throw UserError(scene_->path + ": surface '" + scene_->surfaces[std::size_t(surface)].name +
                        "': the offset " + rgbText(offset) + " is not finite");
    mesh();
    const bool begun = solveBegunOnMesh();
    Scene scene = *scene_;
    for (InputPolygon& p : scene.polygons)
        if (p.surface == surface)
            for (Vec3& v : p.vertices) v += offset;
    Mesh mesh = *mesh_;
    for (InputPolygon& p : mesh.polygons)
        if (p.surface == surface)
            for (Vec3& v : p.vertices) v += offset;
    // Points are shared within a surface only (types.h), so the surface's points move alone.
    std::vector<char> moved_point(mesh.points.size(), 0);
    std::vector<char> is_moved(mesh.size(), 0);
    std::vector<std::size_t> moved;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        Element& e = mesh.elements[i];
        if (e.surface != surface) continue;
        moved.push_back(i);
        is_moved[i] = 1;
        e.centroid += offset;
        for (int v : e.vertex_ids) moved_point[std::size_t(v)] = 1;
    }
    for (std::size_t i = 0; i < mesh.size(); ++i)
        for (int v : mesh.elements[i].vertex_ids)
            if (!is_moved[i] && moved_point[std::size_t(v)])
                throw UserError(scene_->path + ": surface '" + scene_->surfaces[std::size_t(surface)].name +
                                "' shares vertices with another surface and cannot be moved alone");
    for (std::size_t p = 0; p < mesh.points.size(); ++p)
        if (moved_point[p]) mesh.points[p] += offset;

    EditRecord edit;
    edit.iteration = iteration_;
    edit.what = scene_->surfaces[std::size_t(surface)].name + ": moved by " + rgbText(offset);
    const std::size_t n = mesh.size();
    const bool incremental = begun && solver_.entry->traits.incremental && system_->matrix &&
                             state_.unshot.size() == n;
    std::vector<Rgb> shot;  // S = B - dB
    if (incremental)
        for (std::size_t k = 0; k < n; ++k) shot.push_back(state_.radiosity[k] - state_.unshot[k]);
    // The moved shooters' old rows (they spread S_k by them), computed if missing.
    std::vector<std::vector<double>> old_rows(moved.size());
    if (incremental) {
        for (std::size_t a = 0; a < moved.size(); ++a) {
            if (shot[moved[a]] == Rgb(0.0)) continue;
            const std::span<const double> row = ff_matrix_->row(moved[a]);
            old_rows[a].assign(row.begin(), row.end());
        }
    }
    // The old services, kernel and matrix go once the new ones hold what they need (the matrix
    // first: its kernel may use the services' rays), and the meshes they refer to after them.
    const std::shared_ptr<const Mesh> old_mesh = mesh_, old_geometry = geometry_mesh_;
    std::unique_ptr<SceneServices> old_services = std::move(services_);
    std::shared_ptr<FormFactorKernel> old_kernel = std::move(ff_kernel_);
    std::unique_ptr<FormFactorMatrix> old_matrix = std::move(ff_matrix_);
    replaceSceneAndMesh(std::move(scene), std::move(mesh));
    services_ = std::make_unique<SceneServices>(*mesh_);
    geometry_mesh_.reset();  // the new services and matrix are built on mesh_ itself
    all_rows_ = false;
    std::vector<Rgb> change;
    if (old_matrix) {
        const double ff_total = times_.form_factors_s;
        const auto ff_start = Clock::now();
        FormFactorMatrix& f = formFactors();  // a new kernel prepared on the new geometry, no rows
        f.adoptRows(*old_matrix, [&](std::size_t k) { return !is_moved[k]; });
        arena_->execute([&] { f.computeRows(moved); });  // F'_j* of the moved elements
        edit.rows_recomputed = moved.size();
        const Mesh& m = *mesh_;
        if (incremental) change.assign(n, Rgb(0.0));
        // Moved shooters k: rho_j (F'_kj - F_kj) (A_k / A_j) S_k for every j.
        for (std::size_t a = 0; incremental && a < moved.size(); ++a) {
            const std::size_t k = moved[a];
            if (old_rows[a].empty()) continue;
            const std::span<const double> now = f.row(k);
            for (std::size_t j = 0; j < n; ++j) {
                const double d = now[j] - old_rows[a][j];
                if (d != 0.0) change[j] += m.elements[j].reflectance * (d * m.elements[k].area / m.elements[j].area) * shot[k];
            }
        }
        // Other rows k: column j in M patched by reciprocity, F'_kj = F'_jk A_j / A_k.
        for (std::size_t k = 0; k < n; ++k) {
            if (is_moved[k] || !f.hasRow(k)) continue;
            const std::span<const double> row = f.row(k);
            for (const std::size_t j : moved) {
                const double patched = f.row(j)[k] * m.elements[j].area / m.elements[k].area;
                if (incremental && shot[k] != Rgb(0.0))
                    change[j] += m.elements[j].reflectance * ((patched - row[j]) * m.elements[k].area / m.elements[j].area) *
                                 shot[k];  // rho_j (F'_kj - F_kj) (A_k / A_j) S_k
                f.setEntry(k, j, patched);
            }
        }
        times_.form_factors_s = ff_total + std::chrono::duration<double>(Clock::now() - ff_start).count();
    }
    system_.reset();  // it referred to the old matrix and services
    const EditContinuation how = continueAfterEdit(begun, change, std::move(edit), start);
    old_matrix.reset();
    old_kernel.reset();
    old_services.reset();
    return how;
}

bool Driver::solveBegunOnMesh() const {
    return solver_instance_ && system_ && mesh_ && &system_->mesh == mesh_.get() && !state_.radiosity.empty();
}

EditContinuation Driver::continueAfterEdit(bool begun, const std::vector<Rgb>& residual_change, EditRecord edit,
                                           Clock::time_point start) {
    const SolverTraits& traits = solver_.entry->traits;
    if (!begun) {
        // No solve yet: the next beginSolve() starts on the edited scene.
        system_.reset();
        finished_ = true;
        edit.how = EditContinuation::NotBegun;
    } else {
        const Effects& needed = effects();  // of the edited scene
        const bool trivial = !needed.emitters.simulated || !needed.interreflection.simulated;
        const bool goes_on = !trivial && ((traits.incremental && !residual_change.empty()) || traits.warm_start);
        if (!goes_on) {
            beginSolve();  // B = E on the edited scene
            edit.how = EditContinuation::Restarted;
        } else {
            const std::vector<Rgb> radiosity = state_.radiosity;
            buildSystem(false);  // the edited mesh; F kept, or rebuilt by a move (its missing rows computed for AllRows)
            if (traits.incremental) {
                for (std::size_t i = 0; i < residual_change.size(); ++i) {
                    state_.unshot[i] += residual_change[i];     // dB += r' - r
                    state_.radiosity[i] += residual_change[i];  // B = S + dB, S unchanged
                }
                arena_->execute([&] { solver_instance_->resume(*system_, state_); });
                edit.how = EditContinuation::Incremental;
            } else {
                state_ = SolverState{};
                state_.radiosity = radiosity;  // init() starts from the current B
                arena_->execute([&] { solver_instance_->init(*system_, state_); });
                edit.how = EditContinuation::WarmStart;
            }
            initial_residual_ = std::max(initial_residual_, state_.residual_norm);
            finished_ = state_.residual_norm <= summary_.tolerance;
            summary_.converged = finished_;
            summary_.iterations = iteration_;
            summary_.residual = state_.residual_norm;
            record(true);
        }
    }
    edit.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    edits_.push_back(std::move(edit));
    return edits_.back().how;
}

}  // namespace rad
