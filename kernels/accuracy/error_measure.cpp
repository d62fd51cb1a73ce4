// The error measure of accuracy/error_measure.h.
#include "accuracy/error_measure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include <tbb/parallel_for.h>

#include "core/display.h"
#include "core/faces.h"
#include "core/errors.h"
#include "io/output.h"

namespace rad {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kLeftOutBelow = 1e-9;  // of the scene's largest reference value

double channelSum(const Rgb& v) { return v.r + v.g + v.b; }

// How far `point` lies outside element `id` (0 inside), plus its distance to the element's plane.
double outsideDistance(const Mesh& mesh, std::size_t id, const Vec3& point) {
    const Element& e = mesh.elements[id];
    const double plane = std::abs(glm::dot(e.normal, point - e.centroid));
    double outside = 0.0;
    const std::size_t n = e.vertex_ids.size();
    for (std::size_t k = 0; k < n; ++k) {
        const Vec3& a = mesh.points[std::size_t(e.vertex_ids[k])];
        const Vec3& b = mesh.points[std::size_t(e.vertex_ids[(k + 1) % n])];
        const Vec3 edge = b - a;
        const double length = glm::length(edge);
        if (length <= 0.0) continue;
        // Signed distance of the point from the edge's line, positive inside (counter-clockwise).
        const double inside = glm::dot(e.normal, glm::cross(edge, point - a)) / length;
        outside = std::max(outside, -inside);
    }
    return plane + outside;
}

// Of the candidate elements, the one holding `point` (the first with outside distance 0), else
// the nearest; -1 when there are none.
long holderOf(const Mesh& mesh, const std::vector<std::size_t>& candidates, const Vec3& point) {
    long best = -1;
    double best_distance = std::numeric_limits<double>::infinity();
    for (std::size_t i : candidates) {
        const double d = outsideDistance(mesh, i, point);
        if (d < best_distance) best_distance = d, best = long(i);
        if (d == 0.0) break;
    }
    return best;
}

}  // namespace

long locateProbe(const Mesh& mesh, int surface, const Vec3& position) {
    std::vector<std::size_t> on_surface;
    for (std::size_t i = 0; i < mesh.size(); ++i)
        if (mesh.elements[i].surface == surface) on_surface.push_back(i);
    return holderOf(mesh, on_surface, position);
}

Rgb interpolateInElement(const Mesh& mesh, long element, const std::vector<Rgb>& vertex_values, const Vec3& point) {
    const Element& e = mesh.elements[std::size_t(element)];
    const Vec3 p = point - e.normal * glm::dot(e.normal, point - e.centroid);  // onto the element's plane
    const std::size_t n = e.vertex_ids.size();
    std::vector<Vec3> r(n);
    std::vector<double> d(n);
    double scale = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
        r[k] = mesh.points[std::size_t(e.vertex_ids[k])] - p;
        d[k] = glm::length(r[k]);
        scale = std::max(scale, d[k]);
    }
    for (std::size_t k = 0; k < n; ++k)  // at a vertex: its value
        if (d[k] <= 1e-12 * scale) return vertex_values[std::size_t(e.vertex_ids[k])];
    // tan(alpha_k / 2) for the angle alpha_k at p between r_k and r_k+1: |r_k x r_k+1| / (d_k d_k+1 + r_k . r_k+1)
    std::vector<double> half_tan(n);
    for (std::size_t k = 0; k < n; ++k) {
        const std::size_t next = (k + 1) % n;
        const double sine = glm::dot(e.normal, glm::cross(r[k], r[next]));  // d_k d_k+1 sin(alpha_k), signed
        const double cosine = d[k] * d[next] + glm::dot(r[k], r[next]);
        if (std::abs(sine) <= 1e-12 * d[k] * d[next] && glm::dot(r[k], r[next]) < 0.0) {
            // On the edge k, k+1: linear along it.
            const double t = d[k] / (d[k] + d[next]);
            return vertex_values[std::size_t(e.vertex_ids[k])] * (1.0 - t) +
                   vertex_values[std::size_t(e.vertex_ids[next])] * t;
        }
        half_tan[k] = sine / cosine;
    }
    // Mean value coordinates: w_k = (tan(alpha_k-1 / 2) + tan(alpha_k / 2)) / d_k, normalised.
    Rgb sum(0.0);
    double weights = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
        const double w = (half_tan[(k + n - 1) % n] + half_tan[k]) / d[k];
        sum += vertex_values[std::size_t(e.vertex_ids[k])] * w;
        weights += w;
    }
    return weights != 0.0 ? sum / weights : vertex_values[std::size_t(e.vertex_ids[0])];
}

namespace {

struct RegionReference {
    std::string name;
    Rgb mean, standard_error;
};

// Area-mean errors over regions (surfaces or faces) and their worst and mean.
struct RegionErrors {
    std::vector<SurfaceError> regions;
    double max = 0.0, mean = 0.0;  // max_R e_R and sum_R A_R e_R / sum_R A_R
    std::string worst;             // the R of max
    Rgb max_per_channel{0.0}, mean_per_channel{0.0};
    double noise_max = 0.0, noise_mean = 0.0;
    std::size_t channels_left_out = 0;
};

// Region r's solution B_r = sum_{i in r} A_i B_i / sum_{i in r} A_i (region_of[i] = r) against
// its reference R_r: e_rc = |B_rc - R_rc| / R_rc, e_r = max_c e_rc; channels with R_rc at or
// below `floor` (or regions without elements) are left out.
RegionErrors regionErrors(const Mesh& mesh, const std::vector<Rgb>& radiosity, const std::vector<int>& region_of,
                          const std::vector<RegionReference>& references, double floor) {
    const std::size_t count = references.size();
    std::vector<Rgb> weighted(count, Rgb(0.0));
    std::vector<double> area(count, 0.0);
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        weighted[std::size_t(region_of[i])] += mesh.elements[i].area * radiosity[i];
        area[std::size_t(region_of[i])] += mesh.elements[i].area;
    }
    RegionErrors out;
    double area_total = 0.0, noise_area_sum = 0.0, mean_area_sum = 0.0;
    Rgb mean_sum(0.0), channel_area(0.0);
    for (std::size_t r = 0; r < count; ++r) {
        const RegionReference& ref = references[r];
        SurfaceError e;
        e.name = ref.name;
        e.area = area[r];
        e.reference = ref.mean;
        e.solution = area[r] > 0.0 ? weighted[r] / area[r] : Rgb(0.0);
        e.worst_channel = kNaN;
        for (int c = 0; c < 3; ++c) {
            if (!(ref.mean[c] > floor) || area[r] <= 0.0) {
                e.relative_error[c] = kNaN;
                ++out.channels_left_out;
                continue;
            }
            e.relative_error[c] = std::abs(e.solution[c] - ref.mean[c]) / ref.mean[c];  // e_rc
            e.reference_noise = std::max(e.reference_noise, ref.standard_error[c] / ref.mean[c]);
            e.worst_channel =
                std::isnan(e.worst_channel) ? e.relative_error[c] : std::max(e.worst_channel, e.relative_error[c]);
            out.max_per_channel[c] = std::max(out.max_per_channel[c], e.relative_error[c]);
            mean_sum[c] += area[r] * e.relative_error[c];
            channel_area[c] += area[r];
        }
        if (!std::isnan(e.worst_channel)) {
            if (e.worst_channel >= out.max) {
                out.max = e.worst_channel;
                out.worst = e.name;
            }
            out.mean += area[r] * e.worst_channel;
            mean_area_sum += area[r];
            out.noise_max = std::max(out.noise_max, e.reference_noise);
            noise_area_sum += area[r] * e.reference_noise;
            area_total += area[r];
        }
        out.regions.push_back(e);
    }
    if (mean_area_sum > 0.0) out.mean /= mean_area_sum;
    if (area_total > 0.0) out.noise_mean = noise_area_sum / area_total;
    for (int c = 0; c < 3; ++c) out.mean_per_channel[c] = channel_area[c] > 0.0 ? mean_sum[c] / channel_area[c] : kNaN;
    return out;
}

// The measure, with probe k held by element holders[k] (locateProbes) and the smooth
// reconstruction there given by `smooth_at`.
using SmoothAt = std::function<Rgb(std::size_t probe, long holder)>;

ErrorReport measureErrorWith(const Mesh& mesh, const std::vector<Rgb>& radiosity, const Reference& reference,
                             const std::vector<long>& holders, const SmoothAt& smooth_at) {
    if (radiosity.size() != mesh.size()) throw UserError("error measure: the solution does not match the mesh");
    if (holders.size() != reference.probes.size())
        throw UserError("error measure: the probe holders are not those of this reference");
    if (reference.surfaces.size() != mesh.surfaces.size())
        throw UserError("reference for scene '" + reference.scene_name + "' has " +
                        std::to_string(reference.surfaces.size()) + " surfaces, the scene " +
                        std::to_string(mesh.surfaces.size()));
    for (std::size_t s = 0; s < mesh.surfaces.size(); ++s)
        if (reference.surfaces[s].name != mesh.surfaces[s].name)
            throw UserError("reference for scene '" + reference.scene_name + "': surface " + std::to_string(s) +
                            " is '" + reference.surfaces[s].name + "', the scene's is '" + mesh.surfaces[s].name + "'");

    double largest = 0.0;  // the scene's largest reference value, for the left-out threshold
    for (const ReferenceSurface& s : reference.surfaces)
        largest = std::max({largest, s.mean.r, s.mean.g, s.mean.b});
    for (const ReferenceProbe& p : reference.probes)
        largest = std::max({largest, p.radiosity.r, p.radiosity.g, p.radiosity.b});
    const double floor = kLeftOutBelow * largest;

    ErrorReport report;
    // Area means per surface: B_S = sum_{i in S} A_i B_i / sum_{i in S} A_i, and e_S against R_S.
    std::vector<int> surface_of(mesh.size());
    for (std::size_t i = 0; i < mesh.size(); ++i) surface_of[i] = mesh.elements[i].surface;
    std::vector<RegionReference> surface_references;
    for (const ReferenceSurface& r : reference.surfaces) surface_references.push_back({r.name, r.mean, r.standard_error});
    const RegionErrors by_surface = regionErrors(mesh, radiosity, surface_of, surface_references, floor);
    report.surfaces = by_surface.regions;
    report.surface_max = by_surface.max;
    report.worst_surface = by_surface.worst;
    report.surface_mean = by_surface.mean;
    report.surface_max_per_channel = by_surface.max_per_channel;
    report.surface_mean_per_channel = by_surface.mean_per_channel;
    report.noise_surface_max = by_surface.noise_max;
    report.noise_surface_mean = by_surface.noise_mean;
    report.channels_left_out = by_surface.channels_left_out;
    std::vector<double> area(mesh.surfaces.size(), 0.0);
    for (std::size_t s = 0; s < area.size(); ++s) area[s] = by_surface.regions[s].area;

    // The same per face (core/faces.h), where the reference has the mesh's faces.
    // A reference whose faces are its surfaces, one each and in order (no surface has several
    // faces: Lucy's box, whose statue is one curved face), needs no findFaces over the polygons.
    bool one_face_per_surface = reference.faces.size() == reference.surfaces.size();
    for (std::size_t f = 0; one_face_per_surface && f < reference.faces.size(); ++f)
        one_face_per_surface = reference.faces[f].surface == int(f) && reference.faces[f].name == reference.surfaces[f].name;
    if (!reference.faces.empty()) {
        // Each element's face: its surface's one face, or its input polygon's face (none when an
        // element names no input polygon of the mesh, as a kernel outside the tree may leave it).
        std::vector<int> face_of(mesh.size(), -1);
        bool same_faces = true;
        if (one_face_per_surface) {
            for (std::size_t i = 0; i < mesh.size(); ++i) face_of[i] = mesh.elements[i].surface;
        } else {
            const SurfaceFaces faces = findFaces(mesh.surfaces, mesh.polygons);
            same_faces = faces.faces.size() == reference.faces.size();
            for (std::size_t f = 0; same_faces && f < faces.faces.size(); ++f)
                same_faces = faces.faces[f].name == reference.faces[f].name;
            for (std::size_t i = 0; same_faces && i < mesh.size(); ++i) {
                const int polygon = mesh.elements[i].polygon;
                same_faces = polygon >= 0 && std::size_t(polygon) < faces.face_of_polygon.size();
                if (same_faces) face_of[i] = faces.face_of_polygon[std::size_t(polygon)];
            }
        }
        if (same_faces) {
            std::vector<RegionReference> face_references;
            for (const ReferenceFace& r : reference.faces) face_references.push_back({r.name, r.mean, r.standard_error});
            const RegionErrors by_face = regionErrors(mesh, radiosity, face_of, face_references, floor);
            report.faces = by_face.regions;
            report.face_max = by_face.max;
            report.worst_face = by_face.worst;
            report.face_mean = by_face.mean;
            report.noise_face_max = by_face.noise_max;
        }
    }

    // Probes, flat and smooth: per surface sums of |B(p) - R(p)| and of R(p) over its probes.
    std::vector<std::vector<std::size_t>> elements_of(mesh.surfaces.size());
    for (std::size_t i = 0; i < mesh.size(); ++i) elements_of[std::size_t(mesh.elements[i].surface)].push_back(i);
    const std::size_t surfaces = mesh.surfaces.size();
    std::vector<double> reference_sum(surfaces, 0.0), flat_sum(surfaces, 0.0), smooth_sum(surfaces, 0.0),
        noise_sum(surfaces, 0.0);
    std::vector<std::size_t> probes_on(surfaces, 0);
    for (const ReferenceProbe& p : reference.probes) {
        if (p.surface < 0 || std::size_t(p.surface) >= surfaces)
            throw UserError("reference for scene '" + reference.scene_name + "': a probe names no surface of the scene");
        reference_sum[std::size_t(p.surface)] += channelSum(p.radiosity);
        ++probes_on[std::size_t(p.surface)];
    }
    report.element_probe_error.assign(mesh.size(), kNaN);
    std::vector<double> element_error_sum(mesh.size(), 0.0);
    std::vector<int> element_probe_count(mesh.size(), 0);
    for (std::size_t k = 0; k < reference.probes.size(); ++k) {
        const ReferenceProbe& p = reference.probes[k];
        const std::size_t s = std::size_t(p.surface);
        const double level = reference_sum[s] / double(probes_on[s]);  // mean_{q in S} sum_c R_c(q)
        if (!(level > floor) || holders[k] < 0) {  // holders[k] < 0: the surface has no elements
            ++report.probes_left_out;
            continue;
        }
        const std::size_t holder = std::size_t(holders[k]);
        const Rgb flat = radiosity[holder];
        const Rgb smooth = smooth_at(k, long(holder));
        const double flat_error = channelSum(glm::abs(flat - p.radiosity));  // sum_c |B_c(p) - R_c(p)|
        const double smooth_error = channelSum(glm::abs(smooth - p.radiosity));
        flat_sum[s] += flat_error;
        smooth_sum[s] += smooth_error;
        noise_sum[s] += channelSum(p.standard_error);
        report.probe_flat_linf = std::max(report.probe_flat_linf, flat_error / level);
        report.probe_smooth_linf = std::max(report.probe_smooth_linf, smooth_error / level);
        element_error_sum[holder] += smooth_error / level;
        ++element_probe_count[holder];
        ++report.probes;
    }
    // L1: sum_S A_S e_S / sum_S A_S, e_S = sum_p |B(p) - R(p)| / sum_p R(p) over the probes of S.
    double weight_sum = 0.0, flat_l1 = 0.0, smooth_l1 = 0.0, noise_l1 = 0.0;
    for (std::size_t s = 0; s < surfaces; ++s) {
        if (!(reference_sum[s] > floor * double(probes_on[s])) || elements_of[s].empty()) continue;
        weight_sum += area[s];
        report.surfaces[s].probe_l1 = smooth_sum[s] / reference_sum[s];
        report.surfaces[s].probe_flat_l1 = flat_sum[s] / reference_sum[s];
        flat_l1 += area[s] * flat_sum[s] / reference_sum[s];
        smooth_l1 += area[s] * smooth_sum[s] / reference_sum[s];
        noise_l1 += area[s] * noise_sum[s] / reference_sum[s];
    }
    if (weight_sum > 0.0) {
        report.probe_flat_l1 = flat_l1 / weight_sum;
        report.probe_smooth_l1 = smooth_l1 / weight_sum;
        report.noise_probe_l1 = noise_l1 / weight_sum;
    }
    for (std::size_t i = 0; i < mesh.size(); ++i)
        if (element_probe_count[i] > 0) report.element_probe_error[i] = element_error_sum[i] / element_probe_count[i];
    return report;
}

}  // namespace

std::vector<long> locateProbes(const Mesh& mesh, const Reference& reference) {
    std::vector<std::vector<std::size_t>> elements_of(mesh.surfaces.size());
    for (std::size_t i = 0; i < mesh.size(); ++i) elements_of[std::size_t(mesh.elements[i].surface)].push_back(i);
    std::vector<long> holders(reference.probes.size(), -1);
    tbb::parallel_for(std::size_t(0), reference.probes.size(), [&](std::size_t k) {
        const ReferenceProbe& p = reference.probes[k];
        if (p.surface < 0 || std::size_t(p.surface) >= elements_of.size()) return;  // measureErrorWith says so
        holders[k] = holderOf(mesh, elements_of[std::size_t(p.surface)], p.position);
    });
    return holders;
}

ErrorReport measureError(const Mesh& mesh, const std::vector<Rgb>& radiosity, const Reference& reference) {
    return measureError(mesh, radiosity, reference, locateProbes(mesh, reference));
}

ErrorReport measureError(const Mesh& mesh, const std::vector<Rgb>& radiosity, const Reference& reference,
                         const std::vector<long>& holders) {
    if (radiosity.size() != mesh.size()) throw UserError("error measure: the solution does not match the mesh");
    const std::vector<Rgb> at_vertices = vertexAveraged(mesh, radiosity);
    return measureErrorWith(mesh, radiosity, reference, holders, [&](std::size_t probe, long holder) {
        return interpolateInElement(mesh, holder, at_vertices, reference.probes[probe].position);
    });
}

ErrorReport measureError(const Mesh& mesh, const std::vector<Rgb>& radiosity, const Reference& reference,
                         const Display& display) {
    if (radiosity.size() != mesh.size()) throw UserError("error measure: the solution does not match the mesh");
    // The display at every probe first, in parallel (final gathering traces rays there), each
    // probe keyed by its index so the values do not depend on the threads.
    const std::vector<long> holders = locateProbes(mesh, reference);
    std::vector<Rgb> shown(reference.probes.size(), Rgb(0.0));
    tbb::parallel_for(std::size_t(0), reference.probes.size(), [&](std::size_t k) {
        if (holders[k] >= 0) shown[k] = display.radiosityAt(holders[k], reference.probes[k].position, k);
    });
    return measureErrorWith(mesh, radiosity, reference, holders, [&](std::size_t probe, long) { return shown[probe]; });
}

namespace {
nlohmann::json numberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
nlohmann::json rgbOrNull(const Rgb& v) { return {numberOrNull(v.r), numberOrNull(v.g), numberOrNull(v.b)}; }
}  // namespace

nlohmann::json ErrorReport::toJson() const {
    nlohmann::json out;
    out["surface_max"] = surface_max;
    out["worst_surface"] = worst_surface;
    out["surface_mean"] = surface_mean;
    out["surface_max_per_channel"] = rgbOrNull(surface_max_per_channel);
    out["surface_mean_per_channel"] = rgbOrNull(surface_mean_per_channel);
    out["faces_measured"] = facesMeasured();
    out["face_max"] = numberOrNull(face_max);
    out["worst_face"] = worst_face;
    out["face_mean"] = numberOrNull(face_mean);
    out["probe_flat_l1"] = probe_flat_l1;
    out["probe_flat_linf"] = probe_flat_linf;
    out["probe_smooth_l1"] = probe_smooth_l1;
    out["probe_smooth_linf"] = probe_smooth_linf;
    out["probes"] = probes;
    out["probes_left_out"] = probes_left_out;
    out["channels_left_out"] = channels_left_out;
    out["reference_noise"] = {{"surface_max", noise_surface_max},
                              {"surface_mean", noise_surface_mean},
                              {"probe_l1", noise_probe_l1}};
    out["surface_max_at_reference_noise"] = surfaceMaxAtNoise();
    out["probe_l1_at_reference_noise"] = probeL1AtNoise();
    nlohmann::json surfaces = nlohmann::json::array();
    for (const SurfaceError& s : this->surfaces)
        surfaces.push_back({{"name", s.name},
                            {"area", s.area},
                            {"solution", rgbOrNull(s.solution)},
                            {"reference", rgbOrNull(s.reference)},
                            {"relative_error", rgbOrNull(s.relative_error)},
                            {"worst_channel", numberOrNull(s.worst_channel)},
                            {"reference_noise", s.reference_noise},
                            {"probe_l1", s.probe_l1 >= 0 ? nlohmann::json(s.probe_l1) : nlohmann::json(nullptr)},
                            {"probe_flat_l1", s.probe_flat_l1 >= 0 ? nlohmann::json(s.probe_flat_l1) : nlohmann::json(nullptr)}});
    out["surfaces"] = surfaces;
    nlohmann::json face_list = nlohmann::json::array();
    for (const SurfaceError& f : faces)
        face_list.push_back({{"name", f.name},
                             {"area", f.area},
                             {"solution", rgbOrNull(f.solution)},
                             {"reference", rgbOrNull(f.reference)},
                             {"relative_error", rgbOrNull(f.relative_error)},
                             {"worst_channel", numberOrNull(f.worst_channel)},
                             {"reference_noise", f.reference_noise}});
    out["faces"] = face_list;
    return out;
}

std::string ErrorReport::summaryLine() const {
    auto percent = [](double v, bool at_noise) {
        char text[64];
        std::snprintf(text, sizeof text, at_noise ? "%.2g%% (at the reference's noise)" : "%.3g%%", 100.0 * v);
        return std::string(text);
    };
    std::string faces_part;
    if (facesMeasured())
        faces_part = "worst face " + worst_face + " " + percent(face_max, face_max <= 2.0 * noise_face_max) + ", ";
    char line[600];
    std::snprintf(line, sizeof line, "error: %sworst surface %s %s, area-weighted mean %s; probes mean %s, max %.3g%%",
                  faces_part.c_str(), worst_surface.c_str(), percent(surface_max, surfaceMaxAtNoise()).c_str(),
                  percent(surface_mean, surface_mean <= 2.0 * noise_surface_mean).c_str(),
                  percent(probe_smooth_l1, probeL1AtNoise()).c_str(), 100.0 * probe_smooth_linf);
    return line;
}

}  // namespace rad
