// One error measure, used everywhere (run.json, `radiosity solve`, `radiosity study`, the
// benchmarks, the sandbox's accuracy view, the lessons): how far a radiosity solution
// (mesh + B) is from the light in the room, as a scene's Reference measures it.
//
// Surface error. For each surface S and channel c, the solution's area mean
//     B_Sc = sum_{i in S} A_i B_ic / sum_{i in S} A_i
// against the reference's area mean R_Sc:  e_Sc = |B_Sc - R_Sc| / R_Sc.
// A surface's error is its worst channel, e_S = max_c e_Sc. Reported: the worst surface
// (max_S e_S) and the area-weighted mean (sum_S A_S e_S / sum_S A_S), and both per channel.
//
// Face error. The same per face (core/faces.h: a block's five sides), where the reference has
// the faces of the mesh's surfaces: the worst face (max_F e_F, named) and the area-weighted
// mean. A surface's mean can hide a face that is far off; "worst" in the reports is the worst
// face where it is measured.
//
// Probe error. At each probe point p (stratified over every surface), the solution as the
// display reconstructs it: flat (the value of the element holding p) or smooth (the values
// averaged at the element's vertices, Gouraud display, interpolated inside the element with
// mean value coordinates), against the reference's B(p). Per surface, the relative L1 error
//     e_S = sum_{p in S} sum_c |B_c(p) - R_c(p)| / sum_{p in S} sum_c R_c(p);
// reported: L1, the area-weighted mean of e_S over the surfaces, and L-infinity, the largest
// probe error relative to its surface's level, max_p sum_c |B_c(p) - R_c(p)| / mean_{q in S} sum_c R_c(q).
// (Relative to the surface's level, not to R(p) itself: a probe in a contact shadow, where
// R(p) is near 0, would otherwise decide the whole measure.)
//
// The reference's own noise, in the same measure: its relative standard errors aggregated
// like the errors (worst surface, area-weighted mean, mean probe). An error within twice the
// noise is "at the reference's noise": the reference cannot tell it from zero.
//
// Channels (or probes) whose reference value is below 1e-9 of the scene's largest reference
// value have no meaningful relative error and are left out (their count is reported).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "accuracy/reference.h"
#include "core/types.h"

namespace rad {

class Display;  // core/display.h

struct SurfaceError {
    std::string name;
    double area = 0.0;
    Rgb solution{0.0}, reference{0.0};
    Rgb relative_error{0.0};        // e_Sc per channel (NaN where left out)
    double worst_channel = 0.0;     // e_S = max_c e_Sc (NaN: every channel left out)
    double reference_noise = 0.0;   // max_c SE_Sc / R_Sc
    double probe_l1 = kNotMeasured, probe_flat_l1 = kNotMeasured;  // e_S of its probes, smooth and flat
    static constexpr double kNotMeasured = -1.0;
};

struct ErrorReport {
    std::vector<SurfaceError> surfaces;
    double surface_max = 0.0;       // max_S e_S
    std::string worst_surface;      // the S of surface_max
    double surface_mean = 0.0;      // sum_S A_S e_S / sum_S A_S
    // Per face (empty, NaN: the reference has no faces, or not these: computed before faces, or
    // for another version of the scene).
    std::vector<SurfaceError> faces;
    double face_max = std::numeric_limits<double>::quiet_NaN();   // max_F e_F
    std::string worst_face;                                        // the F of face_max
    double face_mean = std::numeric_limits<double>::quiet_NaN();  // sum_F A_F e_F / sum_F A_F
    double noise_face_max = 0.0;
    bool facesMeasured() const { return !faces.empty(); }
    // The worst face where faces are measured, else the worst surface; and its name.
    double worstError() const { return facesMeasured() ? face_max : surface_max; }
    const std::string& worstName() const { return facesMeasured() ? worst_face : worst_surface; }
    Rgb surface_max_per_channel{0.0}, surface_mean_per_channel{0.0};
    double probe_flat_l1 = 0.0, probe_flat_linf = 0.0;
    double probe_smooth_l1 = 0.0, probe_smooth_linf = 0.0;
    std::size_t probes = 0, probes_left_out = 0, channels_left_out = 0;
    // The reference's noise in the same measures.
    double noise_surface_max = 0.0, noise_surface_mean = 0.0, noise_probe_l1 = 0.0;
    // Per element: the mean smooth probe error over the probes inside it, relative to its surface's
    // level (NaN: no probe inside).
    std::vector<double> element_probe_error;

    bool surfaceMaxAtNoise() const { return surface_max <= 2.0 * noise_surface_max; }
    bool probeL1AtNoise() const { return probe_smooth_l1 <= 2.0 * noise_probe_l1; }
    nlohmann::json toJson() const;  // run.json's "error" block (without the per-element values)
    // One line for a terminal: "error: worst surface 3.2% (short_block), mean 0.48%, probes 1.9% ..."
    std::string summaryLine() const;
};

// Throws UserError when the reference does not fit the mesh (other surfaces).
ErrorReport measureError(const Mesh& mesh, const std::vector<Rgb>& radiosity, const Reference& reference);
// Where the reference's probes lie on the mesh: per probe, locateProbe of its surface and
// position (-1: the surface has no elements, or the reference names none of the mesh's). It
// depends on the mesh and the reference alone, and it is most of a measure's cost on a large
// mesh (a scan of the surface's elements per probe: 35-50 ms of CPU on Lucy's box's 33,747
// elements, by perf of the sandbox, where the rest takes a few); a caller that measures many solutions on one
// mesh (the sandbox, every snapshot) computes it once and passes it to the overload below.
std::vector<long> locateProbes(const Mesh& mesh, const Reference& reference);
// The same measure with the probes' holders given (locateProbes of this mesh and reference).
ErrorReport measureError(const Mesh& mesh, const std::vector<Rgb>& radiosity, const Reference& reference,
                         const std::vector<long>& holders);
// The same, with the probes' "smooth" values (probe_smooth_*, SurfaceError::probe_l1,
// element_probe_error) shown by a display kernel (core/display.h, prepared on this mesh and B)
// instead of Gouraud: display.radiosityAt(holder, probe position, probe index). The surface
// errors and the flat probe values are those of the other overload.
ErrorReport measureError(const Mesh& mesh, const std::vector<Rgb>& radiosity, const Reference& reference,
                         const Display& display);

// Where a probe lies: the element of `surface` whose polygon holds `position` (nearest if none
// holds it exactly), or -1 when the surface has no elements.
long locateProbe(const Mesh& mesh, int surface, const Vec3& position);

// The smooth (Gouraud) reconstruction at a point inside element `element`: the vertex
// values interpolated with mean value coordinates (Floater 2003).
Rgb interpolateInElement(const Mesh& mesh, long element, const std::vector<Rgb>& vertex_values, const Vec3& point);

}  // namespace rad
