// The display conformance properties (conformance/display_checks.h).
#include "conformance/display_checks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <thread>

#include "core/display.h"
#include "core/driver.h"
#include "core/random.h"

namespace rad::conformance {
namespace {

// Face `side` (0: at lo, 1: at hi) across `axis` of the box [lo, hi], counter-clockwise seen
// from inside the box (its front faces the box's inside). lo[axis] == hi[axis]: a plate.
InputPolygon boxFace(int axis, int side, const Vec3& lo, const Vec3& hi, int surface) {
    const int b = (axis + 1) % 3, c = (axis + 2) % 3;  // e_b x e_c = e_axis
    const int corners[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    InputPolygon face;
    for (int k = 0; k < 4; ++k) {
        const int* uv = corners[side == 0 ? k : 3 - k];  // side 1 faces -e_axis: reversed
        Vec3 p(0.0);
        p[axis] = side == 0 ? lo[axis] : hi[axis];
        p[b] = uv[0] ? hi[b] : lo[b];
        p[c] = uv[1] ? hi[c] : lo[c];
        face.vertices.push_back(p);
    }
    face.surface = surface;
    face.where = {"check", 0};
    return face;
}

// The furnace: the unit cube closed, one surface, E = 1 and rho = 0.5.
Scene furnaceCube() {
    Scene scene;
    scene.name = "check_furnace";
    scene.path = "check_furnace (built by the check)";
    scene.surfaces.push_back({"furnace", Rgb(0.5), Rgb(1.0)});
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) scene.polygons.push_back(boxFace(axis, side, Vec3(0.0), Vec3(1.0), 0));
    return scene;
}

// An open room: the unit cube without its wall z = 1, the ceiling emitting, coloured walls, and
// a two-sided plate at half height (rays escape, hit backs, are blocked).
Scene openRoom() {
    Scene scene;
    scene.name = "check_open_room";
    scene.path = "check_open_room (built by the check)";
    scene.surfaces = {{"floor", Rgb(0.6), Rgb(0.0)},
                      {"ceiling", Rgb(0.3), Rgb(1.0, 0.9, 0.7)},
                      {"red_wall", Rgb(0.6, 0.2, 0.2), Rgb(0.0)},
                      {"green_wall", Rgb(0.2, 0.6, 0.2), Rgb(0.0)},
                      {"back_wall", Rgb(0.7), Rgb(0.0)},
                      {"plate", Rgb(0.4), Rgb(0.0)}};
    const Vec3 lo(0.0), hi(1.0);
    scene.polygons.push_back(boxFace(1, 0, lo, hi, 0));
    scene.polygons.push_back(boxFace(1, 1, lo, hi, 1));
    scene.polygons.push_back(boxFace(0, 0, lo, hi, 2));
    scene.polygons.push_back(boxFace(0, 1, lo, hi, 3));
    scene.polygons.push_back(boxFace(2, 0, lo, hi, 4));
    const Vec3 plate_lo(0.3, 0.5, 0.3), plate_hi(0.7, 0.5, 0.7);
    scene.polygons.push_back(boxFace(1, 0, plate_lo, plate_hi, 5));  // its top
    scene.polygons.push_back(boxFace(1, 1, plate_lo, plate_hi, 5));  // its bottom
    return scene;
}

struct Probe {
    long element;
    Vec3 point;
};

// A scene's mesh, a solution on it and the points where the display is asked: of every element
// its vertices, its edge midpoints, its centroid and one random point in each triangle of the
// fan from the centroid (elements are convex).
struct Case {
    Mesh mesh;
    std::vector<Rgb> radiosity;
    std::vector<Probe> probes;
};

std::unique_ptr<Case> meshed(const Scene& scene) {
    DriverOptions options;
    options.threads = 1;
    Driver driver(std::make_shared<Scene>(scene), options, RunContext{});
    driver.setMesher(chooseKernel<Mesher>("uniform:max_edge=0.25", "check"));
    auto out = std::make_unique<Case>();
    out->mesh = driver.mesh();
    Rng rng(17, 0);
    for (std::size_t i = 0; i < out->mesh.size(); ++i) {
        const Element& e = out->mesh.elements[i];
        const std::vector<Vec3> v = out->mesh.polygon(i);
        out->probes.push_back({long(i), e.centroid});
        for (std::size_t k = 0; k < v.size(); ++k) {
            const Vec3& next = v[(k + 1) % v.size()];
            out->probes.push_back({long(i), v[k]});
            out->probes.push_back({long(i), 0.5 * (v[k] + next)});
            const double s = std::sqrt(rng.uniform()), t = rng.uniform();  // uniform in (centroid, v_k, next)
            out->probes.push_back({long(i), e.centroid + (v[k] - e.centroid) * (s * (1.0 - t)) + (next - e.centroid) * (s * t)});
        }
    }
    return out;
}

// Distance of a point on the unit cube's surface from the nearest edge of its face: the
// second smallest of its coordinates' distances to {0, 1} (the smallest is its face's, 0).
double edgeDistance(const Vec3& p) {
    double d[3] = {std::min(p.x, 1.0 - p.x), std::min(p.y, 1.0 - p.y), std::min(p.z, 1.0 - p.z)};
    std::sort(d, d + 3);
    return d[1];
}

const char* kMeaning[] = {
    // furnace
    "In a closed box where every surface emits E and reflects rho, B = E / (1 - rho) at every point, so a display "
    "must show that constant everywhere (a random one within its noise); weights that do not sum to 1, or a gather "
    "that drops E or rho, break it.",
    // within range
    "A display that reconstructs B(x) from the element values interpolates them, so it never shows more than the "
    "brightest element or less than the darkest; negative weights, weights summing past 1, or a value taken from the "
    "wrong element break it.",
    // no NaN
    "Every value shown is a finite, non-negative radiosity, also on a vertex or an edge; dividing by a weight or a "
    "distance that is zero there (a point exactly on a vertex) breaks it.",
    // deterministic
    "The same seed and sample key must give the same value however often and in whatever order they are asked; a "
    "random generator kept in the kernel and advanced by every call breaks it.",
    // thread-independent
    "Images are drawn on many threads at once, so a value must not depend on which thread asks for it; a generator "
    "or a scratch buffer shared by the callers breaks it.",
};
enum Property { kFurnace, kRange, kNaN, kDeterministic, kThreads, kCount };
const char* kNames[] = {"furnace", "within range", "no NaN", "deterministic", "thread-independent"};

class DisplayChecker {
public:
    explicit DisplayChecker(const std::string& spec) : choice_(chooseDisplay(spec, "check")) {  // UserError
        report_.stage = "display";
        report_.spec = spec;
        for (int p = 0; p < kCount; ++p) report_.properties.push_back({kNames[p], Outcome::Pass, "", kMeaning[p]});
    }

    CheckReport run() {
        try {
            furnace_ = meshed(furnaceCube());
            furnace_->radiosity.assign(furnace_->mesh.size(), Rgb(1.0 / (1.0 - 0.5)));  // B = E / (1 - rho)
            room_ = meshed(openRoom());
            Rng rng(29, 0);
            for (const Element& e : room_->mesh.elements)  // B_i >= E_i: light on top of the emission
                room_->radiosity.push_back(e.emission + 2.0 * Rgb(rng.uniform(), rng.uniform(), rng.uniform()));
            const auto display = prepared(*room_, 1);
            const std::vector<Rgb> room = values(*display, *room_, 0);
            random_ = room != values(*prepared(*room_, 2), *room_, 0) ||
                      room != values(*display, *room_, room_->probes.size());
            noNaN(room, *room_, "open room");
            const std::vector<Rgb> furnace = values(*prepared(*furnace_, 1), *furnace_, 0);
            noNaN(furnace, *furnace_, "furnace");
            furnaceProperty(furnace);
            withinRange(room);
            deterministic(*display, room);
            threadIndependent(*display, room);
        } catch (const std::exception& e) {
            fail(kNaN, std::string("the display threw: ") + e.what());
            for (int p = 0; p < kCount; ++p)
                if (p != kNaN && report_.properties[std::size_t(p)].numbers.empty()) report_.notRun(std::size_t(p), "not judged: the display threw");
        }
        return report_;
    }

private:
    void fail(Property p, const std::string& numbers) { report_.fail(std::size_t(p), numbers); }
    void note(Property p, const std::string& numbers) { report_.note(std::size_t(p), numbers); }
    void skip(Property p, const std::string& why) { report_.skip(std::size_t(p), why); }

    std::unique_ptr<Display> prepared(const Case& c, std::uint64_t seed) const {
        auto display = choice_.create();
        RunContext context;
        context.seed = seed;
        context.threads = 1;
        display->prepare(c.mesh, c.radiosity, context);
        return display;
    }

    // The display at every probe, probe k asked with sample key k + key_offset.
    static std::vector<Rgb> values(const Display& display, const Case& c, std::size_t key_offset) {
        std::vector<Rgb> out;
        out.reserve(c.probes.size());
        for (std::size_t k = 0; k < c.probes.size(); ++k)
            out.push_back(display.radiosityAt(c.probes[k].element, c.probes[k].point, k + key_offset));
        return out;
    }

    std::string where(const Case& c, std::size_t k) const {
        const Probe& p = c.probes[k];
        return format("element %ld at (%.4g, %.4g, %.4g)", p.element, p.point.x, p.point.y, p.point.z);
    }

    void noNaN(const std::vector<Rgb>& shown, const Case& c, const char* scene) {
        for (std::size_t k = 0; k < shown.size(); ++k)
            for (int ch = 0; ch < 3; ++ch)
                if (!std::isfinite(shown[k][ch]) || shown[k][ch] < 0.0) {
                    fail(kNaN, format("%s, %s, channel %d: %.6g", scene, where(c, k).c_str(), ch, shown[k][ch]));
                    return;
                }
        note(kNaN, format("%s: %zu points (vertices, edge midpoints, inside), every value finite and >= 0", scene, shown.size()));
    }

    void furnaceProperty(const std::vector<Rgb>& shown) {
        const double exact = 2.0;
        for (std::size_t k = 0; k < shown.size(); ++k)
            if (shown[k].r != shown[k].g || shown[k].g != shown[k].b) {
                fail(kFurnace, format("%s: (%.17g, %.17g, %.17g) from a grey solution, expected r = g = b",
                                   where(*furnace_, k).c_str(), shown[k].r, shown[k].g, shown[k].b));
                return;
            }
        if (!random_) {
            double worst = 0.0;
            std::size_t at = 0;
            for (std::size_t k = 0; k < shown.size(); ++k)
                if (std::abs(shown[k].r - exact) > worst) worst = std::abs(shown[k].r - exact), at = k;
            const std::string numbers = format("B = E / (1 - rho) = 2 on every element: worst |B(x) - 2| = %.3g at %s over %zu "
                                            "points, allowed 2e-12", worst, where(*furnace_, at).c_str(), shown.size());
            if (worst > 1e-12 * exact) fail(kFurnace, numbers);
            else note(kFurnace, numbers);
            return;
        }
        // A random display: the mean over the points away from the cube's edges, where the direct
        // light's estimator (1/r^2 across an edge) has a variance that grows without bound.
        double sum = 0.0, sum2 = 0.0;
        std::size_t n = 0;
        for (std::size_t k = 0; k < shown.size(); ++k) {
            if (edgeDistance(furnace_->probes[k].point) < 0.1) continue;
            sum += shown[k].r, sum2 += shown[k].r * shown[k].r, ++n;
        }
        const double mean = sum / double(n);
        const double standard_error = std::sqrt(std::max(0.0, sum2 / double(n) - mean * mean) / double(n - 1));
        const std::string numbers = format("a random display: mean %.6g over %zu points at least 0.1 from the edges, exact 2, "
                                        "|difference| %.3g, allowed 4 standard errors (4 x %.3g); standard error allowed 0.02",
                                        mean, n, std::abs(mean - exact), standard_error);
        if (std::abs(mean - exact) > 4.0 * standard_error + 1e-12 || standard_error > 0.01 * exact) fail(kFurnace, numbers);
        else note(kFurnace, numbers);
    }

    void withinRange(const std::vector<Rgb>& shown) {
        if (random_) {
            skip(kRange, "a random display (its values change with the seed or the key) computes light of its own");
            return;
        }
        Rgb lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
        for (const Rgb& b : room_->radiosity) lo = glm::min(lo, b), hi = glm::max(hi, b);
        for (std::size_t k = 0; k < shown.size(); ++k)
            for (int ch = 0; ch < 3; ++ch) {
                const double slack = 1e-12 * std::max(1.0, std::abs(hi[ch]));
                if (shown[k][ch] < lo[ch] - slack || shown[k][ch] > hi[ch] + slack) {
                    fail(kRange, format("open room, %s, channel %d: %.9g, outside the solution's [%.9g, %.9g]",
                                     where(*room_, k).c_str(), ch, shown[k][ch], lo[ch], hi[ch]));
                    return;
                }
            }
        note(kRange, format("open room, %zu points: every value within the solution's [min, max] per channel "
                         "(red [%.4g, %.4g])", shown.size(), lo.r, hi.r));
    }

    void deterministic(const Display& display, const std::vector<Rgb>& first) {
        for (std::size_t back = first.size(); back-- > 0;) {  // asked again, in reverse order
            const Probe& p = room_->probes[back];
            const Rgb again = display.radiosityAt(p.element, p.point, back);
            if (again != first[back]) {
                fail(kDeterministic, format("open room, %s, key %zu: %.17g the first time, %.17g the second (red)",
                                         where(*room_, back).c_str(), back, first[back].r, again.r));
                return;
            }
        }
        const std::vector<Rgb> other = values(*prepared(*room_, 1), *room_, 0);
        for (std::size_t k = 0; k < other.size(); ++k)
            if (other[k] != first[k]) {
                fail(kDeterministic, format("open room, %s: %.17g from one instance, %.17g from another prepared alike (red)",
                                         where(*room_, k).c_str(), first[k].r, other[k].r));
                return;
            }
        note(kDeterministic, format("open room, %zu points: the same values asked twice, in reverse order, and of a second "
                                 "instance (seed 1)", first.size()));
    }

    void threadIndependent(const Display& display, const std::vector<Rgb>& one_thread) {
        constexpr std::size_t kWorkers = 4;
        std::vector<Rgb> shown(one_thread.size());
        std::vector<std::thread> threads;
        for (std::size_t t = 0; t < kWorkers; ++t)
            threads.emplace_back([&display, &shown, this, t] {
                for (std::size_t k = t; k < shown.size(); k += kWorkers)
                    shown[k] = display.radiosityAt(room_->probes[k].element, room_->probes[k].point, k);
            });
        for (std::thread& thread : threads) thread.join();
        for (std::size_t k = 0; k < shown.size(); ++k)
            if (shown[k] != one_thread[k]) {
                fail(kThreads, format("open room, %s: %.17g on one thread, %.17g on 4 at once (red)", where(*room_, k).c_str(),
                                   one_thread[k].r, shown[k].r));
                return;
            }
        note(kThreads, format("open room, %zu points: the same values on 4 threads at once as on one", shown.size()));
    }

    DisplayChoice choice_;
    std::unique_ptr<Case> furnace_, room_;
    bool random_ = false;
    CheckReport report_;
};

}  // namespace

CheckReport checkDisplay(const std::string& spec) { return DisplayChecker(spec).run(); }

}  // namespace rad::conformance
