// Exact unoccluded form factors between planar convex polygons (see form_factor_math.h).
//
// What: pointToPolygonFormFactor (Lambert's contour formula) and exactFormFactor, the
// polygon-to-polygon form factor F_st = (1/A_s) int int cos cos / (pi r^2), to ~1e-10.
//
// Method:
//  1. Front-side restriction. cos(theta_s) >= 0 iff the target point lies in front of the
//     source plane, cos(theta_t) >= 0 iff the source point lies in front of the target plane,
//     and the two conditions involve different points, so clipping the target to the
//     source's front half-space and the source to the target's gives the exact domain
//     (Sutherland-Hodgman, with vertices within a tolerance of a plane snapped onto it).
//  2. Well-separated pairs (centroid distance > kSeparation * (sum of radii)):
//     F_st A_s = int_{S} F_{dA(x) -> T} dA(x), the inner form factor exact by Lambert's
//     formula (Cohen & Wallace 1993, ch. 4), the outer integral by tensor Gauss-Legendre
//     rules on bilinear patches of the source, orders kLowOrder and kHighOrder compared for
//     the error estimate, globally adaptive (split the worst patch in four). Lambert's sum is
//     evaluated in coordinates centred on the target, R_i x R_i+1 = D x (q_i+1 - q_i)
//     + q_i x q_i+1, so tiny far polygons keep full relative precision.
//  3. Close or touching pairs: Stokes' theorem turns the area integral into a double
//     contour integral (Mitalas & Stephenson 1966; Cohen & Wallace ch. 4; Schroder &
//     Hanrahan 1993, "On the form factor between two polygons"):
//         A_s F_st = (1/2 pi) sum_edges int_{Es} int_{Et} ln(r / r0) dx . dy
//     (sign for counter-clockwise contours seen from each front; r0 any constant, as the
//     contours are closed). The inner integral along a target edge is closed form,
//         int ln sqrt(u^2 + h^2) du = 0.5 u ln(u^2 + h^2) - u + h atan(u / h),
//     the outer one is globally adaptive Gauss-Kronrod (7-15) on each source edge, split at
//     the points nearest to target vertices and edges, with a smoothing change of variable
//     s = phi(tau) that flattens the r ln r singularities at the ends of each piece.
//
// References: M. F. Cohen, J. R. Wallace, Radiosity and Realistic Image Synthesis (1993),
// ch. 4; P. Schroder, P. Hanrahan, On the form factor between two polygons, SIGGRAPH 93;
// G. Mitalas, D. Stephenson, Fortran IV programs to calculate radiant energy interchange
// factors, NRC Canada DBR-CP-25 (1966); R. Piessens et al., QUADPACK (1983) for the
// Gauss-Kronrod 7-15 pair.
#include "core/form_factor_math.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <queue>
#include <vector>

#include "core/geometry.h"

namespace rad {
namespace {

constexpr double kPi = 3.14159265358979323846264338327950288;

// Method selection and tolerances (tuned on a meshed Cornell box and the tests' pairs).
constexpr double kSeparation = 1.5;      // area cubature when D > kSeparation (R_s + R_t)
constexpr int kLowOrder = 3;             // Gauss-Legendre points per direction, estimate
constexpr int kHighOrder = 5;            // ... and result
// Accept when sum |Q_high - Q_low| <= kAreaRelTol |total|: that difference estimates the
// error of the low-order rule; the high-order value returned is typically 1e3-1e5 times
// better (worst 1e-12 relative over all pairs of a meshed Cornell box, against 7/10-point
// rules at 1e-14).
constexpr double kAreaRelTol = 3e-8;
constexpr double kContourRelTol = 1e-11; // |K15 - G7| summed, relative to the total
constexpr int kMaxSplits = 4000;         // per pair: cap on adaptive subdivisions

// ------------------------------------------------------------------------------------------
// Quadrature rules.

// Gauss-Legendre rule with n points, mapped to [0, 1].
struct GaussRule {
    std::vector<double> x, w;
};

GaussRule makeGaussLegendre(int n) {
    GaussRule rule;
    rule.x.resize(n);
    rule.w.resize(n);
    for (int i = 0; i < n; ++i) {
        // Newton on P_n from the Tricomi-like initial guess; P_n by the three-term recurrence
        // k P_k = (2k - 1) x P_k-1 - (k - 1) P_k-2, P_n' = n (x P_n - P_n-1) / (x^2 - 1).
        double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
        double dp = 1.0;
        for (int iter = 0; iter < 100; ++iter) {
            double p0 = 1.0, p1 = x;
            for (int k = 2; k <= n; ++k) {
                const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            if (n == 1) p0 = 1.0;
            dp = n * (x * p1 - p0) / (x * x - 1.0);
            const double dx = p1 / dp;
            x -= dx;
            if (std::abs(dx) < 1e-16) break;
        }
        // Recompute the derivative at the converged node for the weight 2 / ((1-x^2) P_n'^2).
        double p0 = 1.0, p1 = x;
        for (int k = 2; k <= n; ++k) {
            const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
            p0 = p1;
            p1 = p2;
        }
        if (n == 1) p0 = 1.0;
        dp = n * (x * p1 - p0) / (x * x - 1.0);
        rule.x[i] = 0.5 * (1.0 - x);  // ascending on [0, 1]
        rule.w[i] = 1.0 / ((1.0 - x * x) * dp * dp);
    }
    return rule;
}

const GaussRule& gaussRule(int n) {
    static const std::array<GaussRule, 12> rules = [] {
        std::array<GaussRule, 12> r;
        for (int n = 1; n < 12; ++n) r[n] = makeGaussLegendre(n);
        return r;
    }();
    return rules[n];
}

// Gauss-Kronrod 7-15 on [-1, 1] (QUADPACK qk15): abscissae, Kronrod weights, and the Gauss
// weights of the odd-indexed abscissae (the 7-point Gauss rule).
constexpr std::array<double, 8> kGkX = {
    0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
    0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
    0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
    0.207784955007898467600689403773245, 0.000000000000000000000000000000000};
constexpr std::array<double, 8> kGkWK = {
    0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
    0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
    0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
    0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
constexpr std::array<double, 4> kGkWG = {
    0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
    0.381830050505118944950369775488975, 0.417959183673469387755102040816327};

// ------------------------------------------------------------------------------------------
// Polygon preparation.

// The part of a convex polygon with dot(n, x - p) >= 0 (Sutherland-Hodgman); vertices with
// |dot| <= tol count as lying on the plane, so no near-duplicate crossing points appear
// where a polygon touches the plane along an edge or at a vertex. `strictly_front` tells
// whether some vertex is in front by more than tol (otherwise the part has no area in front).
std::vector<Vec3> clipFront(const std::vector<Vec3>& poly, const Vec3& p, const Vec3& n,
                            double tol, bool& strictly_front) {
    const std::size_t count = poly.size();
    std::vector<double> d(count);
    bool any_back = false;
    strictly_front = false;
    for (std::size_t i = 0; i < count; ++i) {
        double di = glm::dot(n, poly[i] - p);
        if (std::abs(di) <= tol) di = 0.0;
        d[i] = di;
        if (di > 0.0) strictly_front = true;
        if (di < 0.0) any_back = true;
    }
    if (!strictly_front) return {};
    if (!any_back) return poly;
    std::vector<Vec3> out;
    out.reserve(count + 1);
    for (std::size_t i = 0; i < count; ++i) {
        const std::size_t j = (i + 1) % count;
        if (d[i] >= 0.0) out.push_back(poly[i]);
        if ((d[i] > 0.0 && d[j] < 0.0) || (d[i] < 0.0 && d[j] > 0.0)) {
            const double t = d[i] / (d[i] - d[j]);  // where the edge crosses the plane
            out.push_back(poly[i] + t * (poly[j] - poly[i]));
        }
    }
    return out;
}

// Drops consecutive vertices closer than eps (zero-length edges).
void removeDuplicates(std::vector<Vec3>& poly, double eps) {
    std::vector<Vec3> out;
    out.reserve(poly.size());
    for (const Vec3& v : poly)
        if (out.empty() || glm::length(v - out.back()) > eps) out.push_back(v);
    while (out.size() > 1 && glm::length(out.front() - out.back()) <= eps) out.pop_back();
    poly.swap(out);
}

// Twice the area times the unit normal, by Newell's sum taken relative to the first vertex
// (geometry.h's newellNormal sums cross products of absolute positions, which loses
// precision for polygons that are small compared to their distance from the origin).
Vec3 localNewell(const std::vector<Vec3>& poly) {
    Vec3 n(0.0);
    for (std::size_t i = 1; i + 1 < poly.size(); ++i)
        n += glm::cross(poly[i] - poly[0], poly[i + 1] - poly[0]);
    return n;
}

Vec3 unitNormal(const std::vector<Vec3>& poly) {
    const Vec3 n = localNewell(poly);
    const double len = glm::length(n);
    return len > 0.0 ? n / len : Vec3(0.0);
}

double area(const std::vector<Vec3>& poly) { return 0.5 * glm::length(localNewell(poly)); }

double circumRadius(const std::vector<Vec3>& poly, const Vec3& c) {
    double r = 0.0;
    for (const Vec3& v : poly) r = std::max(r, glm::length(v - c));
    return r;
}

// ------------------------------------------------------------------------------------------
// Lambert's formula in target-centred coordinates.

// A polygon prepared for many evaluations of Lambert's formula: v_i = center + q_i.
struct LambertPolygon {
    Vec3 center{0.0};
    std::vector<Vec3> q;    // vertices relative to the centre
    std::vector<Vec3> e;    // edge vectors q_i+1 - q_i
    std::vector<Vec3> qxq;  // q_i x q_i+1
};

LambertPolygon prepareLambert(const std::vector<Vec3>& poly) {
    LambertPolygon lp;
    Vec3 mean(0.0);
    for (const Vec3& v : poly) mean += v;
    lp.center = mean / double(poly.size());
    const std::size_t m = poly.size();
    lp.q.resize(m);
    lp.e.resize(m);
    lp.qxq.resize(m);
    for (std::size_t i = 0; i < m; ++i) lp.q[i] = poly[i] - lp.center;
    for (std::size_t i = 0; i < m; ++i) {
        const std::size_t j = (i + 1) % m;
        lp.e[i] = lp.q[j] - lp.q[i];
        lp.qxq[i] = glm::cross(lp.q[i], lp.q[j]);
    }
    return lp;
}

// Lambert's contour formula (Cohen & Wallace ch. 4), the polygon entirely on the point's
// horizon side and facing it: F = -1/(2 pi) sum_i theta_i n . (R_i x R_i+1) / |R_i x R_i+1|,
// the minus because the polygon runs clockwise as seen from p (it faces p).
double lambert(const Vec3& p, const Vec3& n, const LambertPolygon& lp) {
    const Vec3 d = lp.center - p;
    const std::size_t m = lp.q.size();
    double sum = 0.0;
    Vec3 r0 = d + lp.q[0];
    for (std::size_t i = 0; i < m; ++i) {
        const std::size_t j = (i + 1 == m) ? 0 : i + 1;
        const Vec3 r1 = d + lp.q[j];
        // R_i x R_i+1 = (D + q_i) x (D + q_i+1) = D x (q_i+1 - q_i) + q_i x q_i+1
        const Vec3 c = glm::cross(d, lp.e[i]) + lp.qxq[i];
        const double cl = glm::length(c);
        if (cl > 0.0) {
            const double theta = std::atan2(cl, glm::dot(r0, r1));  // angle subtended by edge
            sum += theta * glm::dot(n, c) / cl;
        }
        r0 = r1;
    }
    return -sum / (2.0 * kPi);
}

// ------------------------------------------------------------------------------------------
// Area method: adaptive cubature of Lambert's formula over the source.

// A bilinear patch X(u,v) = P0 (1-u)(1-v) + P1 u (1-v) + P2 u v + P3 (1-u) v; a triangle is
// the patch with P3 = P0 (Duffy's collapsed square).
struct Patch {
    Vec3 p0, p1, p2, p3;
};

struct AreaRegion {
    int patch;
    double u0, u1, v0, v1;
    double value, error;
    bool operator<(const AreaRegion& o) const { return error < o.error; }
};

struct AreaIntegrator {
    std::vector<Patch> patches;
    Vec3 normal;
    LambertPolygon target;

    double rule(const AreaRegion& r, int order) const {
        const GaussRule& g = gaussRule(order);
        const Patch& pt = patches[r.patch];
        const double du = r.u1 - r.u0, dv = r.v1 - r.v0;
        double sum = 0.0;
        for (int a = 0; a < order; ++a) {
            const double u = r.u0 + du * g.x[a];
            double inner = 0.0;
            for (int b = 0; b < order; ++b) {
                const double v = r.v0 + dv * g.x[b];
                const Vec3 x = pt.p0 * ((1 - u) * (1 - v)) + pt.p1 * (u * (1 - v)) +
                               pt.p2 * (u * v) + pt.p3 * ((1 - u) * v);
                const Vec3 xu = (pt.p1 - pt.p0) * (1 - v) + (pt.p2 - pt.p3) * v;
                const Vec3 xv = (pt.p3 - pt.p0) * (1 - u) + (pt.p2 - pt.p1) * u;
                const double jac = std::abs(glm::dot(glm::cross(xu, xv), normal));  // dA/dudv
                inner += g.w[b] * jac * lambert(x, normal, target);
            }
            sum += g.w[a] * inner;
        }
        return sum * du * dv;
    }

    void evaluate(AreaRegion& r) const {
        const double lo = rule(r, kLowOrder);
        r.value = rule(r, kHighOrder);
        r.error = std::abs(r.value - lo);
    }
};

// int_S F_{dA(x) -> T} dA(x) for the clipped pair.
double areaMethod(const std::vector<Vec3>& source, const Vec3& source_normal,
                  const std::vector<Vec3>& target) {
    AreaIntegrator it;
    it.normal = source_normal;
    it.target = prepareLambert(target);
    const std::size_t k = source.size();
    std::size_t i = 1;
    for (; i + 2 < k; i += 2)
        it.patches.push_back({source[0], source[i], source[i + 1], source[i + 2]});
    if (i + 1 < k) it.patches.push_back({source[0], source[i], source[i + 1], source[0]});

    std::priority_queue<AreaRegion> heap;
    double total = 0.0, error = 0.0;
    for (int p = 0; p < int(it.patches.size()); ++p) {
        AreaRegion r{p, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0};
        it.evaluate(r);
        total += r.value;
        error += r.error;
        heap.push(r);
    }
    for (int splits = 0; splits < kMaxSplits && error > kAreaRelTol * std::abs(total) &&
                         error > 1e-300;
         ++splits) {
        const AreaRegion worst = heap.top();
        heap.pop();
        total -= worst.value;
        error -= worst.error;
        const double um = 0.5 * (worst.u0 + worst.u1), vm = 0.5 * (worst.v0 + worst.v1);
        const std::array<std::array<double, 4>, 4> kids = {{{worst.u0, um, worst.v0, vm},
                                                            {um, worst.u1, worst.v0, vm},
                                                            {worst.u0, um, vm, worst.v1},
                                                            {um, worst.u1, vm, worst.v1}}};
        for (const auto& q : kids) {
            AreaRegion r{worst.patch, q[0], q[1], q[2], q[3], 0.0, 0.0};
            it.evaluate(r);
            total += r.value;
            error += r.error;
            heap.push(r);
        }
        if (error < 0.0) error = 0.0;  // rounding of the running sum
    }
    return total;
}

// ------------------------------------------------------------------------------------------
// Contour method: Stokes' double line integral, inner integral in closed form.

struct ContourIntegrator {
    std::vector<Vec3> b;     // target vertices
    std::vector<Vec3> ehat;  // unit target edge directions
    std::vector<double> len; // target edge lengths
    double inv_r0sq = 1.0;
    mutable std::vector<Vec3> w;     // scratch: b_j - x
    mutable std::vector<double> lq;  // scratch: ln(|b_j - x|^2 / r0^2)

    // sum_j coef_j int_{E_j} ln(r / r0) dy . ehat_j at the point x, the constant -L_j of the
    // antiderivative dropped (it integrates to zero around the closed source contour).
    double integrand(const Vec3& x, const double* coef) const {
        const std::size_t m = b.size();
        for (std::size_t j = 0; j < m; ++j) {
            w[j] = b[j] - x;
            const double ww = glm::dot(w[j], w[j]);
            lq[j] = ww > 0.0 ? std::log(ww * inv_r0sq) : 0.0;  // u = 0 there, u ln = 0
        }
        double f = 0.0;
        for (std::size_t j = 0; j < m; ++j) {
            if (coef[j] == 0.0) continue;  // perpendicular edges: dx . dy = 0
            const std::size_t k = (j + 1 == m) ? 0 : j + 1;
            // G(u1) - G(u0) with G(u) = 0.5 u ln((u^2 + h^2) / r0^2) + h atan(u / h):
            // u = (b - x) . ehat at either end; h (atan(u1/h) - atan(u0/h)) = (|w0 x w1| / L)
            // times the angle the edge subtends at x.
            const double u0 = glm::dot(w[j], ehat[j]);
            const double u1 = glm::dot(w[k], ehat[j]);
            double term = 0.5 * (u1 * lq[k] - u0 * lq[j]);
            const double c = glm::length(glm::cross(w[j], w[k]));
            if (c > 0.0) term += (c / len[j]) * std::atan2(c, glm::dot(w[j], w[k]));
            f += coef[j] * term;
        }
        return f;
    }
};

struct ContourPiece {
    int edge;
    double s0, s1;  // piece of the source edge, parameter s in [0, 1]
    double t0, t1;  // sub-interval of the smoothing variable tau in [0, 1]
    double value, error;
    bool operator<(const ContourPiece& o) const { return error < o.error; }
};

// Smoothing change of variable on [0, 1]: s = phi(tau) = tau^3 (10 - 15 tau + 6 tau^2),
// phi' = 30 tau^2 (1 - tau)^2, which turns an r ln r endpoint singularity into tau^5 ln tau.
inline double smoothStep(double t) { return t * t * t * (10.0 + t * (-15.0 + 6.0 * t)); }
inline double smoothStepDerivative(double t) {
    const double a = t * (1.0 - t);
    return 30.0 * a * a;
}

// Parameter of the point of segment a + s d (s in [0, 1]) nearest to the point q, and the
// distance; used to place break points.
double nearestParameter(const Vec3& a, const Vec3& d, const Vec3& q, double& dist) {
    const double dd = glm::dot(d, d);
    const double s = dd > 0.0 ? glm::dot(q - a, d) / dd : 0.0;
    dist = glm::length(a + s * d - q);
    return s;
}

double contourMethod(const std::vector<Vec3>& source, const std::vector<Vec3>& target,
                     double r0) {
    ContourIntegrator ci;
    const std::size_t m = target.size(), k = source.size();
    ci.b = target;
    ci.ehat.resize(m);
    ci.len.resize(m);
    for (std::size_t j = 0; j < m; ++j) {
        const Vec3 e = target[(j + 1) % m] - target[j];
        ci.len[j] = glm::length(e);
        ci.ehat[j] = ci.len[j] > 0.0 ? e / ci.len[j] : Vec3(0.0);
    }
    ci.inv_r0sq = 1.0 / (r0 * r0);
    ci.w.resize(m);
    ci.lq.resize(m);

    // coef[i * m + j] = dx_i . ehat_j for source edge i (dx = a_i+1 - a_i, s in [0, 1]).
    std::vector<double> coef(k * m);
    std::vector<Vec3> dx(k);
    for (std::size_t i = 0; i < k; ++i) {
        dx[i] = source[(i + 1) % k] - source[i];
        for (std::size_t j = 0; j < m; ++j) coef[i * m + j] = glm::dot(dx[i], ci.ehat[j]);
    }

    auto gk15 = [&](ContourPiece& p) {
        const double* c = &coef[std::size_t(p.edge) * m];
        const Vec3& a = source[p.edge];
        const double half = 0.5 * (p.t1 - p.t0), mid = 0.5 * (p.t0 + p.t1);
        const double ds = p.s1 - p.s0;
        auto f = [&](double t) {
            const double s = p.s0 + ds * smoothStep(t);
            return ci.integrand(a + s * dx[p.edge], c) * ds * smoothStepDerivative(t);
        };
        const double fc = f(mid);
        double kron = kGkWK[7] * fc, gauss = kGkWG[3] * fc;
        for (int i = 0; i < 7; ++i) {
            const double f1 = f(mid - half * kGkX[i]), f2 = f(mid + half * kGkX[i]);
            kron += kGkWK[i] * (f1 + f2);
            if (i % 2 == 1) gauss += kGkWG[i / 2] * (f1 + f2);
        }
        p.value = kron * half;
        p.error = std::abs((kron - gauss) * half);
    };

    std::priority_queue<ContourPiece> heap;
    double total = 0.0, error = 0.0, magnitude = 0.0;
    for (std::size_t i = 0; i < k; ++i) {
        bool any = false;
        for (std::size_t j = 0; j < m; ++j) any = any || coef[i * m + j] != 0.0;
        if (!any) continue;
        const double len_s = glm::length(dx[i]);
        if (len_s == 0.0) continue;
        // Break points: nearest points to target vertices and to target edges (where the
        // integrand's derivative is singular or nearly so).
        std::vector<double> breaks = {0.0, 1.0};
        for (std::size_t j = 0; j < m; ++j) {
            double dist = 0.0;
            const double s = nearestParameter(source[i], dx[i], target[j], dist);
            if (s > 0.0 && s < 1.0 && dist < 0.5 * len_s) breaks.push_back(s);
            // Closest approach of the source edge's line to the target edge's line.
            const Vec3 e = target[(j + 1) % m] - target[j];
            const Vec3 nrm = glm::cross(dx[i], e);
            const double nn = glm::dot(nrm, nrm);
            if (nn > 1e-20 * glm::dot(dx[i], dx[i]) * glm::dot(e, e)) {
                const Vec3 r = target[j] - source[i];
                const double sl = glm::dot(glm::cross(r, e), nrm) / nn;
                const double tl = glm::dot(glm::cross(r, dx[i]), nrm) / nn;
                const double gap = std::abs(glm::dot(r, nrm)) / std::sqrt(nn);
                if (sl > 0.0 && sl < 1.0 && tl >= 0.0 && tl <= 1.0 && gap < 0.5 * len_s)
                    breaks.push_back(sl);
            }
        }
        std::sort(breaks.begin(), breaks.end());
        for (std::size_t q = 0; q + 1 < breaks.size(); ++q) {
            if (breaks[q + 1] - breaks[q] < 1e-12) continue;
            ContourPiece p{int(i), breaks[q], breaks[q + 1], 0.0, 1.0, 0.0, 0.0};
            gk15(p);
            total += p.value;
            error += p.error;
            magnitude += std::abs(p.value);
            heap.push(p);
        }
    }
    for (int splits = 0; splits < kMaxSplits && !heap.empty() &&
                         error > kContourRelTol * std::abs(total) && error > 1e-15 * magnitude;
         ++splits) {
        const ContourPiece worst = heap.top();
        heap.pop();
        total -= worst.value;
        error -= worst.error;
        const double tm = 0.5 * (worst.t0 + worst.t1);
        ContourPiece left = worst, right = worst;
        left.t1 = tm;
        right.t0 = tm;
        gk15(left);
        gk15(right);
        total += left.value + right.value;
        error += left.error + right.error;
        heap.push(left);
        heap.push(right);
        if (error < 0.0) error = 0.0;
    }
    // A_s F = (1/2 pi) oint oint ln r dx . dy for counter-clockwise contours seen from the
    // fronts (sign checked against the closed forms in the tests).
    return total / (2.0 * kPi);
}

}  // namespace

double pointToPolygonFormFactor(const Vec3& p, const Vec3& n, const std::vector<Vec3>& polygon) {
    if (polygon.size() < 3) return 0.0;
    const Vec3 pn = unitNormal(polygon);
    if (pn == Vec3(0.0)) return 0.0;
    // Front side only: the point must lie strictly in front of the polygon's plane.
    if (glm::dot(pn, p - polygonCentroid(polygon)) <= 0.0) return 0.0;
    std::vector<Vec3> visible = clipToHalfSpace(polygon, p, n);  // the point's horizon
    if (visible.size() < 3) return 0.0;
    double f = lambert(p, n, prepareLambert(visible));
    return std::clamp(f, 0.0, 1.0);
}

double pointToPolygonFormFactor(const Vec3& p, const Vec3& n, const Vec3* polygon, std::size_t count,
                                const Vec3& polygon_normal, const Vec3& polygon_centroid) {
    if (count < 3 || count > kSmallPolygon) return count < 3 ? 0.0 : pointToPolygonFormFactor(p, n, std::vector<Vec3>(polygon, polygon + count));
    if (glm::dot(polygon_normal, p - polygon_centroid) <= 0.0) return 0.0;  // front side only
    // The polygon clipped to the point's horizon, dot(n, x - p) >= 0 (clipToHalfSpace's rule).
    std::array<Vec3, kSmallPolygon + 1> visible;
    std::size_t m = 0;
    for (std::size_t i = 0; i < count; ++i) {
        const Vec3& a = polygon[i];
        const Vec3& b = polygon[i + 1 == count ? 0 : i + 1];
        const double da = glm::dot(n, a - p), db = glm::dot(n, b - p);
        if (da >= 0.0) visible[m++] = a;
        if ((da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0)) visible[m++] = a + (da / (da - db)) * (b - a);
    }
    if (m < 3) return 0.0;
    // Lambert's formula in centre-relative coordinates, as prepareLambert + lambert compute it.
    Vec3 mean(0.0);
    for (std::size_t i = 0; i < m; ++i) mean += visible[i];
    const Vec3 center = mean / double(m);
    std::array<Vec3, kSmallPolygon + 1> q;
    for (std::size_t i = 0; i < m; ++i) q[i] = visible[i] - center;
    const Vec3 d = center - p;
    double sum = 0.0;
    Vec3 r0 = d + q[0];
    for (std::size_t i = 0; i < m; ++i) {
        const std::size_t j = (i + 1 == m) ? 0 : i + 1;
        const Vec3 r1 = d + q[j];
        const Vec3 c = glm::cross(d, q[j] - q[i]) + glm::cross(q[i], q[j]);  // R_i x R_i+1
        const double cl = glm::length(c);
        if (cl > 0.0) sum += std::atan2(cl, glm::dot(r0, r1)) * glm::dot(n, c) / cl;  // theta_i n.c / |c|
        r0 = r1;
    }
    return std::clamp(-sum / (2.0 * kPi), 0.0, 1.0);
}

double exactAreaFormFactor(const std::vector<Vec3>& source, const std::vector<Vec3>& target,
                           FormFactorMethod method) {
    if (source.size() < 3 || target.size() < 3) return 0.0;
    const Vec3 ns = unitNormal(source), nt = unitNormal(target);
    if (ns == Vec3(0.0) || nt == Vec3(0.0)) return 0.0;
    const double diam_s = polygonDiameter(source), diam_t = polygonDiameter(target);
    const double tol = 1e-12 * (diam_s + diam_t);  // "on the plane" for clipping
    const Vec3 cs0 = polygonCentroid(source), ct0 = polygonCentroid(target);

    bool front = false;
    std::vector<Vec3> t = clipFront(target, cs0, ns, tol, front);  // cos(theta_s) >= 0
    if (!front) return 0.0;
    std::vector<Vec3> s = clipFront(source, ct0, nt, tol, front);  // cos(theta_t) >= 0
    if (!front) return 0.0;
    removeDuplicates(t, 1e-3 * tol);
    removeDuplicates(s, 1e-3 * tol);
    if (s.size() < 3 || t.size() < 3) return 0.0;
    if (area(s) <= 1e-15 * diam_s * diam_s || area(t) <= 1e-15 * diam_t * diam_t)
        return 0.0;

    const Vec3 cs = polygonCentroid(s), ct = polygonCentroid(t);
    const double rs = circumRadius(s, cs), rt = circumRadius(t, ct);
    const double dist = glm::length(cs - ct);
    double result = 0.0;
    const bool far = dist > kSeparation * (rs + rt);
    if (method == FormFactorMethod::Cubature ||
        (method == FormFactorMethod::Auto && far)) {
        result = areaMethod(s, ns, t);
    } else {
        result = contourMethod(s, t, dist + rs + rt);
    }
    return std::max(result, 0.0);
}

double exactFormFactor(const std::vector<Vec3>& source, const std::vector<Vec3>& target) {
    const double a = area(source);
    if (!(a > 0.0)) return 0.0;
    return exactAreaFormFactor(source, target) / a;
}

}  // namespace rad
