// Exact (unoccluded) form factors between planar convex polygons, and Lambert's formula for
// a differential area to a polygon.
//
// What: F_st = (1/A_s) int_As int_At cos(theta_s) cos(theta_t) / (pi r^2) dA_t dA_s for two
// one-sided planar convex polygons that see each other fully (no occluders), accurate to
// about 1e-10 relative for any pair: far apart, touching along an edge or at a vertex,
// straddling each other's plane, tiny or sliver-shaped.
//
// Method (details in form_factor_math.cpp):
//  * both polygons are first clipped to the front half-space of the other's plane, which
//    makes both cosines non-negative everywhere (cf. Cohen & Wallace 1993, ch. 4);
//  * well-separated pairs: globally adaptive tensor Gauss-Legendre cubature over the source
//    of Lambert's exact point-to-polygon form factor (Cohen & Wallace ch. 4; Baum,
//    Rushmeier & Winget 1989), two orders compared for the error estimate;
//  * close or touching pairs: the double contour integral obtained with Stokes' theorem
//    (Mitalas & Stephenson 1966; Cohen & Wallace ch. 4; Schroder & Hanrahan 1993), with
//    the inner line integral in closed form and the outer one by adaptive Gauss-Kronrod.
#pragma once

#include <cstddef>
#include <vector>

#include "core/types.h"

namespace rad {

// Differential area at p with unit normal n to a planar polygon, unoccluded (Lambert):
// F = 1/(2 pi) sum_i theta_i n.(R_i x R_i+1)/|R_i x R_i+1|, R_i = v_i - p, after clipping the
// polygon to the point's horizon (dot(n, x - p) >= 0). Only the polygon's front side (the
// side its counter-clockwise order faces) receives: if that side faces away from p the
// result is 0. Result in [0, 1].
double pointToPolygonFormFactor(const Vec3& p, const Vec3& n, const std::vector<Vec3>& polygon);

// The same for a polygon of `count` vertices (at most kSmallPolygon) whose unit normal and
// centroid the caller knows, without allocating: for inner loops (hierarchical radiosity's
// links). The same arithmetic as above, so the same values.
inline constexpr std::size_t kSmallPolygon = 15;
double pointToPolygonFormFactor(const Vec3& p, const Vec3& n, const Vec3* polygon, std::size_t count,
                                const Vec3& polygon_normal, const Vec3& polygon_centroid);

// F from `source` to `target` (planar, convex, one-sided, counter-clockwise seen from the
// front), unoccluded. Only front sides exchange energy; coplanar or back-to-back pairs give
// exactly 0. F_st and F_ts are computed independently of each other (reciprocity
// A_s F_st = A_t F_ts holds to about 1e-10 relative).
double exactFormFactor(const std::vector<Vec3>& source, const std::vector<Vec3>& target);

// Which integration exactAreaFormFactor uses: Auto picks by separation (what
// exactFormFactor does); the others force one method, for cross-checks and experiments.
enum class FormFactorMethod { Auto, Contour, Cubature };

// The same quantity times the source's area: A_s F_st (symmetric in its two arguments up to
// the accuracy of the integration). Cubature is only accurate for pairs that do not touch.
double exactAreaFormFactor(const std::vector<Vec3>& source, const std::vector<Vec3>& target,
                           FormFactorMethod method = FormFactorMethod::Auto);

}  // namespace rad
