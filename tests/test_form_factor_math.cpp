// Tests of kernels/core/form_factor_math: Lambert's point-to-polygon formula and the exact
// polygon-to-polygon form factor.
//
// References used here, all independent of the code under test:
//  * closed forms for parallel opposed and perpendicular edge-sharing rectangles (Howell's
//    catalogue C-11 and C-14; Cohen & Wallace 1993, ch. 4), evaluated in long double;
//  * a coaxial disk bracketed by inscribed and circumscribed regular polygons;
//  * a brute-force reference: Lambert's formula re-implemented here in long double, integrated
//    over the source by composite Gauss-Legendre rules on a mesh graded geometrically toward
//    every source edge and vertex (where the integrand's derivative is singular);
//  * a long double area-by-area Gauss product rule for tiny, far-apart polygons.
#include "core/form_factor_math.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "core/geometry.h"

namespace rad {
namespace {

using Poly = std::vector<Vec3>;
constexpr long double kPiL = 3.141592653589793238462643383279502884L;

// ------------------------------------------------------------------------------------------
// Independent references.

// Howell C-11: identical directly opposed rectangles a x b at distance c.
double parallelRectangles(long double a, long double b, long double c) {
    const long double x = a / c, y = b / c;
    const long double x1 = std::sqrt(1 + x * x), y1 = std::sqrt(1 + y * y);
    const long double s = 0.5L * std::log((1 + x * x) * (1 + y * y) / (1 + x * x + y * y)) +
                          x * y1 * std::atan(x / y1) + y * x1 * std::atan(y / x1) -
                          x * std::atan(x) - y * std::atan(y);
    return double(2 * s / (kPiL * x * y));
}

// Howell C-14: from A1 = w x l to A2 = h x l, perpendicular, sharing the edge of length l.
double perpendicularRectangles(long double l, long double w, long double h) {
    const long double W = w / l, H = h / l, W2 = W * W, H2 = H * H, S = W2 + H2;
    const long double r = std::sqrt(S);
    const long double lnterm = std::log((1 + W2) * (1 + H2) / (1 + S)) +
                               W2 * std::log(W2 * (1 + S) / ((1 + W2) * S)) +
                               H2 * std::log(H2 * (1 + S) / ((1 + H2) * S));
    const long double s =
        W * std::atan(1 / W) + H * std::atan(1 / H) - r * std::atan(1 / r) + 0.25L * lnterm;
    return double(s / (kPiL * W));
}

// Parallel axis-aligned rectangles [x1,x2] x [y1,y2] (z = 0) and [u1,u2] x [v1,v2] (z = c),
// any overlap or offset: A1 F12 = (1/2 pi) sum (-1)^(i+j+k+l) G(x_i - u_k, y_j - v_l), with
// G(x, y) = x s_y atan(x / s_y) + y s_x atan(y / s_x) - (c^2 / 2) ln(x^2 + y^2 + c^2),
// s_y = sqrt(y^2 + c^2) (superposition of the corner-to-corner form; Howell C-12 family).
double parallelOffsetRectangles(long double x1, long double x2, long double y1, long double y2,
                                long double u1, long double u2, long double v1, long double v2,
                                long double c) {
    auto g = [c](long double x, long double y) {
        const long double sy = std::sqrt(y * y + c * c), sx = std::sqrt(x * x + c * c);
        long double r = -0.5L * c * c * std::log(x * x + y * y + c * c);
        if (x != 0) r += x * sy * std::atan(x / sy);
        if (y != 0) r += y * sx * std::atan(y / sx);
        return r;
    };
    const long double xs[2] = {x1, x2}, ys[2] = {y1, y2}, us[2] = {u1, u2}, vs[2] = {v1, v2};
    long double sum = 0;
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
            for (int k = 0; k < 2; ++k)
                for (int l = 0; l < 2; ++l)
                    sum += ((i + j + k + l) % 2 ? -1 : 1) * g(xs[i] - us[k], ys[j] - vs[l]);
    return double(sum / (2 * kPiL) / ((x2 - x1) * (y2 - y1)));
}

using VecL = glm::tvec3<long double>;
VecL toL(const Vec3& v) { return VecL(v.x, v.y, v.z); }

// Lambert's formula in long double, the polygon assumed on the point's horizon side and
// facing it (oriented counter-clockwise from its front, so clockwise as seen from p).
long double lambertL(const VecL& p, const VecL& n, const std::vector<VecL>& poly) {
    long double sum = 0;
    for (std::size_t i = 0; i < poly.size(); ++i) {
        const VecL r0 = poly[i] - p, r1 = poly[(i + 1) % poly.size()] - p;
        const VecL c = glm::cross(r0, r1);
        const long double cl = std::sqrt(glm::dot(c, c));
        if (cl > 0) sum += std::atan2(cl, glm::dot(r0, r1)) * glm::dot(n, c) / cl;
    }
    return -sum / (2 * kPiL);
}

// The same in double precision, for speed in the brute-force reference (its own code).
double lambertD(const Vec3& p, const Vec3& n, const Poly& poly) {
    double sum = 0;
    for (std::size_t i = 0; i < poly.size(); ++i) {
        const Vec3 r0 = poly[i] - p, r1 = poly[(i + 1) % poly.size()] - p;
        const Vec3 c = glm::cross(r0, r1);
        const double cl = glm::length(c);
        if (cl > 0) sum += std::atan2(cl, glm::dot(r0, r1)) * glm::dot(n, c) / cl;
    }
    return -sum / (2 * M_PI);
}

// Gauss-Legendre nodes/weights on [0, 1], long double, by Newton's method.
void gaussL(int n, std::vector<long double>& x, std::vector<long double>& w) {
    x.resize(n);
    w.resize(n);
    for (int i = 0; i < n; ++i) {
        long double z = std::cos(kPiL * (i + 0.75L) / (n + 0.5L)), dp = 1;
        for (int it = 0; it < 100; ++it) {
            long double p0 = 1, p1 = z;
            for (int k = 2; k <= n; ++k) {
                const long double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (z * p1 - p0) / (z * z - 1);
            const long double dz = p1 / dp;
            z -= dz;
            if (std::abs(dz) < 1e-19L) break;
        }
        x[i] = (1 - z) / 2;
        w[i] = 1 / ((1 - z * z) * dp * dp);
    }
}

// Composite rule on [0, 1] graded geometrically toward 0 (if `low`) and toward 1 (if `high`).
void gradedRule(int levels, int order, bool low, bool high, std::vector<long double>& x,
                std::vector<long double>& w) {
    std::vector<long double> gx, gw;
    gaussL(order, gx, gw);
    std::vector<long double> cuts = {0, 1};
    if (low && high) {
        cuts = {0.5L};
        for (int k = 1; k <= levels; ++k) {
            cuts.push_back(std::ldexp(1.0L, -k - 1));
            cuts.push_back(1 - std::ldexp(1.0L, -k - 1));
        }
        cuts.push_back(0);
        cuts.push_back(1);
    } else if (high) {
        cuts = {0};
        for (int k = 1; k <= levels; ++k) cuts.push_back(1 - std::ldexp(1.0L, -k));
        cuts.push_back(1);
    }
    std::sort(cuts.begin(), cuts.end());
    x.clear();
    w.clear();
    for (std::size_t c = 0; c + 1 < cuts.size(); ++c)
        for (int i = 0; i < order; ++i) {
            x.push_back(cuts[c] + (cuts[c + 1] - cuts[c]) * gx[i]);
            w.push_back((cuts[c + 1] - cuts[c]) * gw[i]);
        }
}

// Normal and area by Newell's sum relative to the first vertex, in long double (precise for
// tiny polygons far from the origin).
VecL newellL(const Poly& p) {
    VecL n(0);
    for (std::size_t i = 1; i + 1 < p.size(); ++i)
        n += glm::cross(toL(p[i]) - toL(p[0]), toL(p[i + 1]) - toL(p[0]));
    return n;
}
Vec3 normalOf(const Poly& p) {
    const VecL n = newellL(p);
    const long double len = std::sqrt(glm::dot(n, n));
    return len > 0 ? Vec3(n / len) : Vec3(0.0);
}
double areaOf(const Poly& p) {
    const VecL n = newellL(p);
    return double(0.5L * std::sqrt(glm::dot(n, n)));
}

// Brute-force F_st: clip both polygons to each other's front (geometry.h's clipper), then
// integrate Lambert's formula (this file's own) over the clipped source, summing in long double. The source is split into triangles
// from its centroid to pieces of its edges (cut where target vertices project onto them, the
// places where the integrand's derivative may be singular), each mapped from the unit square
// (x = c + u (a + v (b - a) - c)) with rules graded toward the edge (u = 1) and both ends.
double bruteForce(const Poly& source, const Poly& target, int levels = 16, int order = 5) {
    const Vec3 ns = normalOf(source), nt = normalOf(target);
    const Poly t = clipToHalfSpace(target, source[0], ns);
    const Poly s = clipToHalfSpace(source, target[0], nt);
    if (s.size() < 3 || t.size() < 3) return 0.0;
    std::vector<VecL> tl;
    for (const Vec3& v : t) tl.push_back(toL(v));
    std::vector<long double> ux, uw, vx, vw;
    gradedRule(levels, order, false, true, ux, uw);
    gradedRule(levels, order, true, true, vx, vw);
    const VecL c = toL(polygonCentroid(s)), nl = toL(ns);
    long double total = 0;
    for (std::size_t e = 0; e < s.size(); ++e) {
        const VecL a0 = toL(s[e]), b0 = toL(s[(e + 1) % s.size()]), d = b0 - a0;
        const long double dd = glm::dot(d, d);
        if (dd == 0) continue;
        std::vector<long double> cuts = {0, 1};
        for (const VecL& q : tl) {
            const long double p = glm::dot(q - a0, d) / dd;
            const VecL off = a0 + p * d - q;
            if (p > 1e-9L && p < 1 - 1e-9L && glm::dot(off, off) < dd) cuts.push_back(p);
        }
        std::sort(cuts.begin(), cuts.end());
        for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
            const VecL a = a0 + cuts[k] * d, b = a0 + cuts[k + 1] * d;
            const long double twice_area = glm::dot(glm::cross(a - c, b - c), nl);
            if (twice_area <= 0) continue;  // Jacobian = twice_area * u
            for (std::size_t i = 0; i < ux.size(); ++i) {
                long double inner = 0;
                for (std::size_t j = 0; j < vx.size(); ++j) {
                    const VecL x = c + ux[i] * (a + vx[j] * (b - a) - c);
                    inner += vw[j] * lambertD(Vec3(x), ns, t);
                }
                total += uw[i] * ux[i] * twice_area * inner;
            }
        }
    }
    return double(total / areaOf(source));
}

// Area-by-area Gauss product rule in long double for smooth (well separated) pairs: each
// convex polygon as a fan of triangles, each triangle a collapsed square with n x n points.
double areaProductRule(const Poly& source, const Poly& target, int n) {
    std::vector<long double> gx, gw;
    gaussL(n, gx, gw);
    auto points = [&](const Poly& p, std::vector<VecL>& x, std::vector<long double>& w) {
        const VecL nrm = toL(normalOf(p));
        for (std::size_t k = 1; k + 1 < p.size(); ++k) {
            const VecL a = toL(p[0]), b = toL(p[k]), c = toL(p[k + 1]);
            const long double twice_area = glm::dot(glm::cross(b - a, c - a), nrm);
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    const long double u = gx[i], v = gx[j];
                    x.push_back(a + u * (b - a) + u * v * (c - b));
                    w.push_back(gw[i] * gw[j] * u * twice_area);
                }
        }
    };
    std::vector<VecL> xs, xt;
    std::vector<long double> ws, wt;
    points(source, xs, ws);
    points(target, xt, wt);
    const VecL ns = toL(normalOf(source)), nt = toL(normalOf(target));
    long double total = 0;
    for (std::size_t i = 0; i < xs.size(); ++i)
        for (std::size_t j = 0; j < xt.size(); ++j) {
            const VecL d = xt[j] - xs[i];
            const long double r2 = glm::dot(d, d);
            total += ws[i] * wt[j] * glm::dot(ns, d) * -glm::dot(nt, d) / (kPiL * r2 * r2);
        }
    return double(total / areaOf(source));
}

// ------------------------------------------------------------------------------------------
// Geometry builders.

// Axis-aligned rectangle helpers: corners CCW seen from the side `n` points to.
Poly rectangle(const Vec3& origin, const Vec3& edge_u, const Vec3& edge_v) {
    return {origin, origin + edge_u, origin + edge_u + edge_v, origin + edge_v};
}

Poly reversed(Poly p) {
    std::reverse(p.begin(), p.end());
    return p;
}

// Orthonormal u, v with u x v = n.
void frame(const Vec3& n, Vec3& u, Vec3& v) {
    const Vec3 a = std::abs(n.x) < 0.7 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    u = glm::normalize(glm::cross(a, n));
    v = glm::cross(n, u);
}

// Random convex polygon: k points at sorted angles on an ellipse, CCW about n.
Poly randomConvex(std::mt19937& rng, const Vec3& center, const Vec3& n, int k, double size) {
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    Vec3 u, v;
    frame(n, u, v);
    const double rot = 2 * M_PI * uni(rng), ra = size * (0.4 + uni(rng)), rb = size * (0.2 + uni(rng));
    std::vector<double> ang(k);
    for (int i = 0; i < k; ++i) ang[i] = 2 * M_PI * (i + 0.8 * uni(rng)) / k;
    std::sort(ang.begin(), ang.end());
    Poly p;
    for (double a : ang) {
        const double x = ra * std::cos(a), y = rb * std::sin(a);
        const double xr = x * std::cos(rot) - y * std::sin(rot), yr = x * std::sin(rot) + y * std::cos(rot);
        p.push_back(center + xr * u + yr * v);
    }
    return p;
}

Vec3 randomUnit(std::mt19937& rng) {
    std::normal_distribution<double> g(0.0, 1.0);
    return glm::normalize(Vec3(g(rng), g(rng), g(rng)));
}

// Checks F_st and F_ts against references and reciprocity; returns the worst errors seen.
struct Errors {
    double rel = 0.0, recip = 0.0;
};

void checkPair(const Poly& s, const Poly& t, double ref_st, double ref_ts, double tol,
               Errors& worst, const char* what) {
    const double f_st = exactFormFactor(s, t), f_ts = exactFormFactor(t, s);
    const double as = areaOf(s), at = areaOf(t);
    const double e1 = std::abs(f_st - ref_st) / std::max(std::abs(ref_st), 1e-12);
    const double e2 = std::abs(f_ts - ref_ts) / std::max(std::abs(ref_ts), 1e-12);
    EXPECT_LE(e1, tol) << what << ": F_st " << f_st << " ref " << ref_st;
    EXPECT_LE(e2, tol) << what << ": F_ts " << f_ts << " ref " << ref_ts;
    const double g = std::max(as * f_st, at * f_ts);
    const double rec = g > 0 ? std::abs(as * f_st - at * f_ts) / g : 0.0;
    EXPECT_LE(rec, 1e-9) << what << ": reciprocity " << as * f_st << " vs " << at * f_ts;
    worst.rel = std::max({worst.rel, e1, e2});
    worst.recip = std::max(worst.recip, rec);
}

// ------------------------------------------------------------------------------------------
// Lambert's point-to-polygon formula.

TEST(PointToPolygon, ReferenceValues) {
    const Vec3 o(0.0), z(0, 0, 1);
    // Square [0,1]^2 at height 1, facing down (CCW seen from below).
    const Poly corner = reversed(rectangle(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, 1, 0)));
    EXPECT_NEAR(pointToPolygonFormFactor(o, z, corner), 0.1385316060, 1e-10);
    const Poly centred = reversed(rectangle(Vec3(-0.5, -0.5, 1), Vec3(1, 0, 0), Vec3(0, 1, 0)));
    EXPECT_NEAR(pointToPolygonFormFactor(o, z, centred), 0.2394564705, 1e-10);
    // Vertical square x = 1, y, z in [0,1], facing -x.
    const Poly wall = rectangle(Vec3(1, 0, 0), Vec3(0, 0, 1), Vec3(0, 1, 0));
    ASSERT_LT(polygonUnitNormal(wall).x, 0.0);
    EXPECT_NEAR(pointToPolygonFormFactor(o, z, wall), 0.0557341970, 1e-10);
    // Starting vertex does not matter.
    Poly rotated = corner;
    std::rotate(rotated.begin(), rotated.begin() + 1, rotated.end());
    EXPECT_NEAR(pointToPolygonFormFactor(o, z, rotated), 0.1385316060, 1e-10);
    // Back side: nothing.
    EXPECT_EQ(pointToPolygonFormFactor(o, z, reversed(corner)), 0.0);
    // Below the horizon: nothing; straddling the horizon: only the upper half counts.
    const Poly below = reversed(rectangle(Vec3(0, 0, -1), Vec3(0, 1, 0), Vec3(1, 0, 0)));
    EXPECT_EQ(pointToPolygonFormFactor(o, z, below), 0.0);
    const Poly straddle = rectangle(Vec3(1, 0, -1), Vec3(0, 0, 2), Vec3(0, 1, 0));
    EXPECT_NEAR(pointToPolygonFormFactor(o, z, straddle), 0.0557341970, 1e-10);
}

TEST(PointToPolygon, CoaxialDiskBracketedByPolygons) {
    const Vec3 o(0.0), z(0, 0, 1);
    for (double h : {0.1, 1.0, 3.0}) {
        for (double r : {0.2, 1.0, 5.0}) {
            const int n = 2048;
            Poly inner, outer;
            const double ro = r / std::cos(M_PI / n);  // circumscribed polygon's radius
            for (int i = n - 1; i >= 0; --i) {           // clockwise from above: faces down
                const double a = 2 * M_PI * i / n;
                inner.push_back(Vec3(r * std::cos(a), r * std::sin(a), h));
                outer.push_back(Vec3(ro * std::cos(a), ro * std::sin(a), h));
            }
            const double disk = r * r / (h * h + r * r);
            const double fi = pointToPolygonFormFactor(o, z, inner);
            const double fo = pointToPolygonFormFactor(o, z, outer);
            EXPECT_LE(fi, disk + 1e-12) << h << " " << r;
            EXPECT_GE(fo, disk - 1e-12) << h << " " << r;
            EXPECT_NEAR(fi, disk, 1e-5 * disk);
            EXPECT_NEAR(fo, disk, 1e-5 * disk);
        }
    }
}

TEST(PointToPolygon, MatchesLongDoubleLambertAtRandom) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    int nonzero = 0;
    for (int trial = 0; trial < 300; ++trial) {
        const Vec3 p(uni(rng), uni(rng), uni(rng)), n = randomUnit(rng);
        const Vec3 c = p + 2.0 * Vec3(uni(rng), uni(rng), uni(rng));
        const Poly poly = randomConvex(rng, c, randomUnit(rng), 3 + trial % 5, 0.5);
        const double f = pointToPolygonFormFactor(p, n, poly);
        // Reference: clip to the horizon, keep only a front-facing polygon, long double sum.
        double ref = 0.0;
        if (glm::dot(polygonUnitNormal(poly), p - poly[0]) > 0) {
            const Poly vis = clipToHalfSpace(poly, p, n);
            std::vector<VecL> vl;
            for (const Vec3& v : vis) vl.push_back(toL(v));
            if (vl.size() >= 3) ref = double(lambertL(toL(p), toL(n), vl));
        }
        EXPECT_NEAR(f, ref, 1e-13 + 1e-11 * ref) << trial;
        EXPECT_GE(f, 0.0);
        EXPECT_LE(f, 1.0);
        nonzero += f > 0;
    }
    EXPECT_GT(nonzero, 50);
}

// ------------------------------------------------------------------------------------------
// Closed forms.

TEST(ExactFormFactor, OpposedRectangles) {
    struct Case {
        double a, b, c, ref;
    };
    Errors worst;
    for (const Case& k : {Case{1, 1, 1, 0.1998248957}, Case{1, 1, 0.5, 0.4152532836},
                          Case{1, 1, 2, 0.0685895888}, Case{2, 1, 1, 0.2858753849}}) {
        const Poly s = rectangle(Vec3(0), Vec3(k.a, 0, 0), Vec3(0, k.b, 0));
        const Poly t = reversed(rectangle(Vec3(0, 0, k.c), Vec3(k.a, 0, 0), Vec3(0, k.b, 0)));
        EXPECT_NEAR(parallelRectangles(k.a, k.b, k.c), k.ref, 1e-10);
        EXPECT_NEAR(parallelOffsetRectangles(0, k.a, 0, k.b, 0, k.a, 0, k.b, k.c), k.ref, 1e-10);
        checkPair(s, t, k.ref, k.ref, 1e-9, worst, "opposed");
    }
    // A sweep through both methods (contour when close, cubature when far), and tilted/shifted
    // copies to remove the axis alignment.
    for (double c : {0.01, 0.05, 0.2, 0.7, 1.3, 2.2, 3.0, 5.0, 10.0, 40.0}) {
        for (double a : {0.3, 1.0, 2.5}) {
            const double ref = parallelRectangles(a, 1.0, c);
            const Poly s = rectangle(Vec3(0), Vec3(a, 0, 0), Vec3(0, 1, 0));
            const Poly t = reversed(rectangle(Vec3(0, 0, c), Vec3(a, 0, 0), Vec3(0, 1, 0)));
            checkPair(s, t, ref, ref, 1e-8, worst, "opposed sweep");
            const glm::dmat3 rot = glm::dmat3(Vec3(0.36, 0.48, -0.8), Vec3(-0.8, 0.6, 0.0),
                                              Vec3(0.48, 0.64, 0.6));  // exact rotation
            Poly sr, tr;
            for (const Vec3& v : s) sr.push_back(rot * v + Vec3(0.3, -1.7, 2.9));
            for (const Vec3& v : t) tr.push_back(rot * v + Vec3(0.3, -1.7, 2.9));
            checkPair(sr, tr, ref, ref, 1e-8, worst, "opposed rotated");
        }
    }
    std::printf("opposed rectangles: worst relative error %.2e, reciprocity %.2e\n", worst.rel,
                worst.recip);
}

TEST(ExactFormFactor, PerpendicularRectanglesSharingAnEdge) {
    struct Case {
        double l, w, h, ref;
    };
    Errors worst;
    for (const Case& k : {Case{1, 1, 1, 0.2000437761}, Case{1, 1, 2, 0.2328526028},
                          Case{1, 2, 1, 0.1164263014}, Case{2, 1, 1, 0.2406360062},
                          Case{1, 0.01, 1, perpendicularRectangles(1, 0.01, 1)},
                          Case{1, 5, 0.02, perpendicularRectangles(1, 5, 0.02)}}) {
        EXPECT_NEAR(perpendicularRectangles(k.l, k.w, k.h), k.ref, 1e-10);
        // A1 in the plane z = 0 (x in [0,w], y in [0,l]) facing +z; A2 in x = 0 facing +x.
        const Poly a1 = rectangle(Vec3(0), Vec3(k.w, 0, 0), Vec3(0, k.l, 0));
        const Poly a2 = rectangle(Vec3(0), Vec3(0, k.l, 0), Vec3(0, 0, k.h));
        ASSERT_GT(polygonUnitNormal(a2).x, 0.0);
        const double ref21 = k.ref * k.w / k.h;  // reciprocity of the closed form
        checkPair(a1, a2, k.ref, ref21, 1e-9, worst, "perpendicular");
    }
    std::printf("perpendicular rectangles: worst relative error %.2e, reciprocity %.2e\n",
                worst.rel, worst.recip);
}

// The six faces of the unit cube, each meshed m x m, CCW seen from inside.
std::vector<Poly> cubeFaces(int m) {
    std::vector<Poly> out;
    const double h = 1.0 / m;
    struct Face {
        Vec3 origin, u, v;
    };
    // u x v points inward for each face (so the sub-squares are CCW seen from inside).
    const Face faces[6] = {{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)},   // z = 0, +z
                           {Vec3(0, 0, 1), Vec3(0, 1, 0), Vec3(1, 0, 0)},   // z = 1, -z
                           {Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)},   // x = 0, +x
                           {Vec3(1, 0, 0), Vec3(0, 0, 1), Vec3(0, 1, 0)},   // x = 1, -x
                           {Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 0)},   // y = 0, +y
                           {Vec3(0, 1, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)}};  // y = 1, -y
    for (const Face& f : faces) {
        EXPECT_GT(glm::dot(glm::cross(f.u, f.v), Vec3(0.5) - f.origin), 0.0);
        for (int i = 0; i < m; ++i)
            for (int j = 0; j < m; ++j)
                out.push_back(rectangle(f.origin + (i * h) * f.u + (j * h) * f.v, h * f.u, h * f.v));
    }
    return out;
}

TEST(ExactFormFactor, UnitCube) {
    const std::vector<Poly> faces = cubeFaces(1);
    const double opp = exactFormFactor(faces[0], faces[1]);
    const double adj = exactFormFactor(faces[0], faces[2]);
    EXPECT_NEAR(opp, 0.1998248957, 1e-10);
    EXPECT_NEAR(adj, 0.2000437761, 1e-10);
    EXPECT_NEAR(opp + 4 * adj, 1.0, 1e-9);
    for (std::size_t i = 0; i < faces.size(); ++i) {
        double row = 0;
        for (std::size_t j = 0; j < faces.size(); ++j) row += exactFormFactor(faces[i], faces[j]);
        EXPECT_NEAR(row, 1.0, 1e-9) << i;
        EXPECT_EQ(exactFormFactor(faces[i], faces[i]), 0.0);
    }
}

TEST(ExactFormFactor, UnitCubeMeshed4x4RowsSumToOne) {
    const std::vector<Poly> el = cubeFaces(4);
    const double area = 1.0 / 16;
    double worst_row = 0, worst_recip = 0;
    std::vector<double> f(el.size() * el.size());
    for (std::size_t i = 0; i < el.size(); ++i)
        for (std::size_t j = 0; j < el.size(); ++j) f[i * el.size() + j] = exactFormFactor(el[i], el[j]);
    for (std::size_t i = 0; i < el.size(); ++i) {
        double row = 0;
        for (std::size_t j = 0; j < el.size(); ++j) {
            row += f[i * el.size() + j];
            const double a = f[i * el.size() + j], b = f[j * el.size() + i];
            if (a > 0) worst_recip = std::max(worst_recip, std::abs(a - b) / a);
            EXPECT_NEAR(a * area, b * area, 1e-9 * std::max(a, b) * area) << i << " " << j;
            if (i / 16 == j / 16) {
                EXPECT_EQ(a, 0.0);  // coplanar, same face
            }
        }
        worst_row = std::max(worst_row, std::abs(row - 1.0));
        EXPECT_NEAR(row, 1.0, 1e-6) << i;
    }
    std::printf("meshed cube: worst |row sum - 1| %.2e, worst reciprocity %.2e\n", worst_row,
                worst_recip);
    EXPECT_LT(worst_row, 1e-8);
}

// ------------------------------------------------------------------------------------------
// Hard cases.

TEST(ExactFormFactor, TinySquaresFarApart) {
    const double a = 1e-4;
    const Poly s = rectangle(Vec3(0.2, 0.3, 0.1), Vec3(a, 0, 0), Vec3(0, a, 0));
    const Poly t = reversed(rectangle(Vec3(0.2, 0.3, 1.1), Vec3(a, 0, 0), Vec3(0, a, 0)));
    // Reference: long double 4x4 per triangle product rule (the kernel is smooth here, the
    // error term is O((a/c)^8) ~ 1e-32).
    const double ref = areaProductRule(s, t, 4);
    EXPECT_NEAR(ref, a * a / M_PI, 1e-6 * ref);  // leading order a^2 / (pi c^2)
    EXPECT_NEAR(ref, 3.1830988e-9, 1e-15);
    Errors worst;
    checkPair(s, t, ref, ref, 1e-9, worst, "tiny");
    // Tilted tiny triangles, general position.
    std::mt19937 rng(3);
    for (int k = 0; k < 10; ++k) {
        const Vec3 cs(0.5, 0.5, 0.0), ct = cs + 1.5 * randomUnit(rng);
        const Vec3 d = glm::normalize(ct - cs);
        const Poly ps = randomConvex(rng, cs, glm::normalize(d + 0.5 * randomUnit(rng)), 3 + k % 3, 1e-4);
        const Poly pt = randomConvex(rng, ct, glm::normalize(-d + 0.5 * randomUnit(rng)), 3 + k % 4, 3e-5);
        const double r_st = areaProductRule(ps, pt, 4), r_ts = areaProductRule(pt, ps, 4);
        if (r_st <= 0) continue;
        checkPair(ps, pt, r_st, r_ts, 1e-9, worst, "tiny random");
    }
    std::printf("tiny pairs: worst relative error %.2e, reciprocity %.2e\n", worst.rel, worst.recip);
}

TEST(ExactFormFactor, ZeroCases) {
    const Poly s = rectangle(Vec3(0), Vec3(1, 0, 0), Vec3(0, 1, 0));
    // Coplanar, touching along an edge / overlapping / apart.
    EXPECT_EQ(exactFormFactor(s, rectangle(Vec3(1, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0))), 0.0);
    EXPECT_EQ(exactFormFactor(s, rectangle(Vec3(0.5, 0.5, 0), Vec3(1, 0, 0), Vec3(0, 1, 0))), 0.0);
    EXPECT_EQ(exactFormFactor(s, reversed(rectangle(Vec3(3, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)))), 0.0);
    // Back to back.
    const Poly back = reversed(s);
    EXPECT_EQ(exactFormFactor(s, back), 0.0);
    EXPECT_EQ(exactFormFactor(back, s), 0.0);
    // Target behind the source plane (facing it), and target in front but facing away.
    EXPECT_EQ(exactFormFactor(s, rectangle(Vec3(0, 0, -1), Vec3(1, 0, 0), Vec3(0, 1, 0))), 0.0);
    EXPECT_EQ(exactFormFactor(s, rectangle(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, 1, 0))), 0.0);
    // Perpendicular, sharing an edge, but the target faces away from the source.
    EXPECT_EQ(exactFormFactor(s, rectangle(Vec3(0), Vec3(0, 0, 1), Vec3(0, 1, 0))), 0.0);
    // Degenerate input.
    EXPECT_EQ(exactFormFactor(s, {Vec3(0, 0, 1), Vec3(1, 0, 1), Vec3(2, 0, 1)}), 0.0);
    EXPECT_EQ(exactFormFactor(s, {}), 0.0);
}

// Random pairs against the brute-force reference: general position, sharing a vertex,
// sharing an edge, straddling each other's plane, almost touching, slivers. (Sharply folded
// edge-sharing pairs, whose Lambert integrand has steep interior ridges that the graded
// reference resolves poorly, are covered by the closed-polyhedra test below.)
TEST(ExactFormFactor, RandomPairsMatchBruteForce) {
    std::mt19937 rng(2024);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    Errors general, vertex, edge, straddle, near, sliver;
    int nonzero = 0;
    constexpr double kTol = 1e-7;  // the requirement is 1e-6; the reference is good to ~1e-9
    // General position, at distances from touching-close to far.
    for (int k = 0; k < 8; ++k) {
        const Vec3 cs(uni(rng), uni(rng), uni(rng));
        const double dist = 0.3 * std::pow(20.0, uni(rng));
        const Vec3 ct = cs + dist * randomUnit(rng);
        const Vec3 d = glm::normalize(ct - cs);
        const Poly s = randomConvex(rng, cs, glm::normalize(d + 0.7 * randomUnit(rng)), 3 + k % 4, 0.5);
        const Poly t = randomConvex(rng, ct, glm::normalize(-d + 0.7 * randomUnit(rng)), 3 + (k / 2) % 4, 0.4);
        const double r_st = bruteForce(s, t), r_ts = bruteForce(t, s);
        nonzero += r_st > 0;
        checkPair(s, t, r_st, r_ts, kTol, general, "general");
    }
    // Sharing a vertex: translate the target so one of its vertices is the source's.
    for (int k = 0; k < 5; ++k) {
        const Vec3 ns = randomUnit(rng);
        const Poly s = randomConvex(rng, Vec3(0.1, 0.2, 0.3), ns, 3 + k % 3, 0.5);
        Poly t = randomConvex(rng, Vec3(0.0), glm::normalize(-ns + 1.2 * randomUnit(rng)), 3 + k % 4, 0.5);
        const Vec3 shift = s[k % s.size()] - t[0];
        for (Vec3& v : t) v += shift;
        const double r_st = bruteForce(s, t, 22, 6), r_ts = bruteForce(t, s, 22, 6);
        nonzero += r_st > 0;
        checkPair(s, t, r_st, r_ts, kTol, vertex, "vertex-sharing");
    }
    // Sharing an edge (fully, or partly along it) at dihedral opening angles.
    for (double opening : {0.7, 1.2, M_PI / 2, 2.2, 3.0}) {
        const Vec3 ns = randomUnit(rng);
        const Poly s = randomConvex(rng, Vec3(0.4, -0.2, 0.1), ns, 4 + int(opening) % 3, 0.5);
        const Vec3 a = s[0], b = s[1], dir = glm::normalize(b - a);
        const Vec3 inward = glm::cross(ns, dir);  // into the source, in its plane
        const Vec3 w = std::cos(opening) * inward + std::sin(opening) * ns;
        const double h = 0.2 + 0.6 * uni(rng);
        Poly t = {b, a, a + h * w - 0.2 * uni(rng) * dir, b + h * w + 0.3 * uni(rng) * dir};
        if (glm::dot(polygonUnitNormal(t), polygonCentroid(s) - a) < 0) t = reversed(t);
        const double r_st = bruteForce(s, t, 22, 6), r_ts = bruteForce(t, s, 22, 6);
        nonzero += r_st > 0;
        checkPair(s, t, r_st, r_ts, kTol, edge, "edge-sharing");
        Poly t2 = {a + 0.7 * (b - a), a + 0.2 * (b - a), a + h * w, b + h * w};
        if (glm::dot(polygonUnitNormal(t2), polygonCentroid(s) - a) < 0) t2 = reversed(t2);
        checkPair(s, t2, bruteForce(s, t2, 22, 6), bruteForce(t2, s, 22, 6), kTol, edge,
                  "partial edge");
    }
    // Straddling: the target crosses the source's plane (and vice versa), at dihedral
    // openings of 40 to 80 degrees (sharper folds: see the closed-polyhedra test).
    for (int k = 0; k < 4; ++k) {
        const Poly s = rectangle(Vec3(0), Vec3(1, 0, 0), Vec3(0, 1, 0));
        const Vec3 c(0.5 + 1.5 * (uni(rng) - 0.5), 0.5 + 1.5 * (uni(rng) - 0.5), 0.1 + 0.3 * uni(rng));
        const double az = 2 * M_PI * uni(rng), beta = (10 + 40 * uni(rng)) * M_PI / 180;
        const Vec3 nt(std::cos(beta) * std::cos(az), std::cos(beta) * std::sin(az), -std::sin(beta));
        const Poly t = randomConvex(rng, c, nt, 4 + k % 3, 0.6);
        // The clipped source has a kink along the target's plane: the graded reference needs
        // more levels here (at 22 x 6 it was off by up to 2e-7 for pairs clang drew; the
        // argument order of the Vec3 constructors above differs between compilers, so
        // gcc and clang test different pairs).
        const double r_st = bruteForce(s, t, 30, 8), r_ts = bruteForce(t, s, 30, 8);
        nonzero += r_st > 0;
        checkPair(s, t, r_st, r_ts, kTol, straddle, "straddling");
    }
    // Almost touching: an edge-sharing configuration pulled apart by tiny gaps; and parallel
    // squares stacked very close (closed form).
    for (double gap : {1e-3, 1e-5, 1e-7}) {
        const Poly s = rectangle(Vec3(0), Vec3(1, 0, 0), Vec3(0, 1, 0));
        const Poly t = rectangle(Vec3(-gap, 0, gap), Vec3(0, 1, 0), Vec3(-0.3, 0, 1));
        const double r_st = bruteForce(s, t, 22, 6), r_ts = bruteForce(t, s, 22, 6);
        checkPair(s, t, r_st, r_ts, kTol, near, "almost touching");
        const Poly u = reversed(rectangle(Vec3(0.5, 0.2, 10 * gap), Vec3(1, 0, 0), Vec3(0, 1, 0)));
        const double ref = parallelOffsetRectangles(0, 1, 0, 1, 0.5, 1.5, 0.2, 1.2, 10 * gap);
        checkPair(s, u, ref, ref, 1e-8, near, "parallel close");
    }
    // Slivers: a long thin triangle near, touching (along an edge), and far from a square.
    for (double width : {1e-2, 1e-4}) {
        const Poly s = rectangle(Vec3(0), Vec3(1, 0, 0), Vec3(0, 1, 0));
        const Poly t1 = {Vec3(0.1, 0.5, 0.3), Vec3(0.9, 0.5 + width, 0.3), Vec3(0.9, 0.5, 0.3 + width)};
        const Poly t2 = {Vec3(0.0, 0.0, 0.0), Vec3(0.0, 1.0, width), Vec3(0.0, 1.0, 0.0)};
        const Poly t3 = {Vec3(2.1, 0.5, 3.0), Vec3(2.0, 0.5, 3.0 + width), Vec3(-1.0, 0.5 + width, 2.0)};
        for (const Poly& t : {t1, t2, t3}) {
            const Poly tt = glm::dot(polygonUnitNormal(t), Vec3(0.5, 0.5, 0) - t[0]) > 0 ? t : reversed(t);
            checkPair(s, tt, bruteForce(s, tt, 22, 6), bruteForce(tt, s, 22, 6), kTol, sliver, "sliver");
        }
    }
    EXPECT_GT(nonzero, 15);
    std::printf("vs brute force (worst relative error / reciprocity):\n"
                "  general %.2e / %.2e\n  vertex-sharing %.2e / %.2e\n  edge-sharing %.2e / %.2e\n"
                "  straddling %.2e / %.2e\n  almost touching %.2e / %.2e\n  slivers %.2e / %.2e\n",
                general.rel, general.recip, vertex.rel, vertex.recip, edge.rel, edge.recip,
                straddle.rel, straddle.recip, near.rel, near.recip, sliver.rel, sliver.recip);
}

// Both methods on the same separated pairs: the contour integral and the cubature must agree
// (each forced through FormFactorMethod) where both are accurate.
TEST(ExactFormFactor, ContourAndCubatureAgreeWhenSeparated) {
    std::mt19937 rng(99);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    double worst = 0;
    for (int k = 0; k < 40; ++k) {
        const Vec3 cs(uni(rng), uni(rng), uni(rng));
        const Vec3 ct = cs + (1.2 + 2.0 * uni(rng)) * randomUnit(rng);
        const Vec3 d = glm::normalize(ct - cs);
        const Poly s = randomConvex(rng, cs, glm::normalize(d + 0.8 * randomUnit(rng)), 3 + k % 5, 0.3);
        const Poly t = randomConvex(rng, ct, glm::normalize(-d + 0.8 * randomUnit(rng)), 3 + k % 4, 0.3);
        const double a = exactAreaFormFactor(s, t, FormFactorMethod::Contour);
        const double b = exactAreaFormFactor(s, t, FormFactorMethod::Cubature);
        const double c = exactAreaFormFactor(s, t);
        EXPECT_NEAR(a, b, 1e-10 * std::max(a, b) + 1e-16) << k;
        EXPECT_TRUE(c == a || c == b);
        if (a > 0) worst = std::max(worst, std::abs(a - b) / a);
    }
    std::printf("contour vs cubature on separated pairs: worst relative difference %.2e\n", worst);
}

// Closed convex polyhedra with inward-facing faces: every face sees exactly the rest, so each
// row sums to 1 exactly. Random tetrahedra (every pair shares an edge, at any dihedral angle,
// including very sharp ones), perturbed octahedra (edge- and vertex-sharing and opposite
// faces) and a thin wedge (a sharply folded pair of long faces).
void checkClosed(const std::vector<Poly>& faces, double tol, double& worst) {
    for (std::size_t i = 0; i < faces.size(); ++i) {
        double row = 0;
        for (std::size_t j = 0; j < faces.size(); ++j) {
            const double f = exactFormFactor(faces[i], faces[j]);
            row += f;
            const double g = exactFormFactor(faces[j], faces[i]);
            const double ai = areaOf(faces[i]), aj = areaOf(faces[j]);
            EXPECT_NEAR(ai * f, aj * g, 1e-9 * std::max(ai * f, aj * g)) << i << " " << j;
        }
        worst = std::max(worst, std::abs(row - 1));
        EXPECT_NEAR(row, 1.0, tol) << "face " << i;
    }
}

// Orient each face of a convex polyhedron toward the inside point `inside`.
std::vector<Poly> inward(std::vector<Poly> faces, const Vec3& inside) {
    for (Poly& f : faces)
        if (glm::dot(normalOf(f), inside - f[0]) < 0) f = reversed(f);
    return faces;
}

TEST(ExactFormFactor, ClosedPolyhedraRowsSumToOne) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    double worst = 0;
    for (int k = 0; k < 12; ++k) {
        Vec3 p[4];
        for (Vec3& v : p) v = Vec3(uni(rng), uni(rng), uni(rng));
        if (k % 3 == 2) p[3] = 0.5 * (p[0] + p[1]) + 0.05 * (p[2] - p[0]) + 0.02 * randomUnit(rng);  // flat
        const Vec3 c = 0.25 * (p[0] + p[1] + p[2] + p[3]);
        checkClosed(inward({{p[0], p[1], p[2]}, {p[0], p[1], p[3]}, {p[0], p[2], p[3]}, {p[1], p[2], p[3]}}, c),
                    1e-9, worst);
    }
    for (int k = 0; k < 3; ++k) {
        Vec3 v[6] = {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1)};
        for (Vec3& x : v) x += 0.15 * Vec3(uni(rng), uni(rng), uni(rng));
        std::vector<Poly> faces;
        for (int a : {0, 1})
            for (int b : {2, 3})
                for (int c : {4, 5}) faces.push_back({v[a], v[b], v[c]});
        checkClosed(inward(faces, Vec3(0.0)), 1e-9, worst);
    }
    // Thin wedge prism: cross-section a triangle with a 0.1 rad apex, length 2.
    const double half = 0.05;
    const Vec3 a0(0, 0, 0), b0(1, std::tan(half), 0), c0(1, -std::tan(half), 0), len(0, 0, 2);
    checkClosed(inward({{a0, b0, c0}, {a0 + len, b0 + len, c0 + len}, {a0, b0, b0 + len, a0 + len},
                        {b0, c0, c0 + len, b0 + len}, {c0, a0, a0 + len, c0 + len}},
                       (a0 + b0 + c0) / 3.0 + 0.5 * len),
                1e-9, worst);
    std::printf("closed polyhedra: worst |row sum - 1| %.2e\n", worst);
}

// Throughput on the pairs of a Cornell-box-like mesh of 0.05 m quads in a 0.55 m box (a
// sample of all ordered pairs); printed, with only a very loose bound asserted.
TEST(ExactFormFactor, Throughput) {
    const double box = 0.55, h = 0.05;
    const int m = 11;
    std::vector<Poly> el;
    struct Face {
        Vec3 origin, u, v;
    };
    const Face faces[6] = {{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)},
                           {Vec3(0, 0, 1), Vec3(0, 1, 0), Vec3(1, 0, 0)},
                           {Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)},
                           {Vec3(1, 0, 0), Vec3(0, 0, 1), Vec3(0, 1, 0)},
                           {Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 0)},
                           {Vec3(0, 1, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)}};
    for (const Face& f : faces)
        for (int i = 0; i < m; ++i)
            for (int j = 0; j < m; ++j)
                el.push_back(rectangle(box * f.origin + (i * h) * f.u + (j * h) * f.v, h * f.u, h * f.v));
    const std::size_t n = el.size();
    std::size_t pairs = 0;
    double checksum = 0;
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < n; i += 3)  // every third source, all targets
        for (std::size_t j = 0; j < n; ++j) {
            checksum += exactFormFactor(el[i], el[j]);
            ++pairs;
        }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("throughput: %zu pairs in %.3f s = %.0f pairs/s (one core), mean row sum %.9f\n",
                pairs, secs, pairs / secs, checksum / ((n + 2) / 3));
    EXPECT_NEAR(checksum / ((n + 2) / 3), 1.0, 1e-6);
    EXPECT_GT(pairs / secs, 1000.0);
}

}  // namespace
}  // namespace rad
