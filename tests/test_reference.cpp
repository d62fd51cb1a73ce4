// The reference path tracer (kernels/accuracy/path_tracer.cpp) and the reference file
// (kernels/accuracy/reference.cpp): analytic answers within the tracer's own standard errors
// (the furnace, B = E / (1 - rho) in closed rooms), energy balance in the cube room, a
// reflection-free room (B = E with no paths), bit-for-bit determinism across thread counts,
// the JSON round trip and its errors, the scene hash, and a Cornell box sanity check.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "accuracy/path_tracer.h"
#include "accuracy/reference.h"
#include "core/errors.h"
#include "scene/scene_loader.h"
#include "scene_builders.h"

namespace rad {
namespace {

namespace fs = std::filesystem;

std::string scenePath(const std::string& relative) { return std::string(RAD_SOURCE_DIR) + "/scenes/" + relative; }

// Small runs: a few seconds for the whole file.
PathTracerOptions smallOptions(std::uint64_t seed = 1, int threads = 0) {
    PathTracerOptions options;
    options.seed = seed;
    options.threads = threads;
    options.probes_per_surface = 8;
    options.paths_per_probe = 256;
    options.min_paths_per_surface = 4096;
    options.max_paths_per_surface = 16384;
    return options;
}

long counter(const Reference& r, const char* name) { return r.provenance.at(name).get<long>(); }

// Every surface mean and every probe within 4 standard errors of `exact` (all channels), the
// standard errors positive and below `max_relative_error` of it.
void expectEverywhere(const Reference& r, double exact, double max_relative_error) {
    for (const ReferenceSurface& s : r.surfaces)
        for (int c = 0; c < 3; ++c) {
            EXPECT_GT(s.standard_error[c], 0.0) << s.name;
            EXPECT_LT(s.standard_error[c], max_relative_error * exact) << s.name;
            EXPECT_NEAR(s.mean[c], exact, 4.0 * s.standard_error[c]) << s.name << " channel " << c;
        }
    for (const ReferenceProbe& p : r.probes)
        for (int c = 0; c < 3; ++c) {
            EXPECT_GT(p.standard_error[c], 0.0);
            EXPECT_NEAR(p.radiosity[c], exact, 4.0 * p.standard_error[c])
                << r.surfaces[std::size_t(p.surface)].name << " probe at " << p.position.x << " " << p.position.y << " "
                << p.position.z;
        }
}

TEST(ReferencePathTracer, FurnaceGivesTwoEverywhere) {
    // Closed unit cube, rho = 0.5, E = 1 on every face: B = E / (1 - rho) = 2 exactly.
    const Scene scene = loadScene(scenePath("furnace_cube/furnace_cube.json"));
    const Reference r = computeReference(scene, smallOptions(), RunContext{});
    ASSERT_EQ(r.surfaces.size(), scene.surfaces.size());
    ASSERT_EQ(r.probes.size(), 8u * scene.surfaces.size());
    for (std::size_t s = 0; s < scene.surfaces.size(); ++s) {
        EXPECT_EQ(r.surfaces[s].name, scene.surfaces[s].name);
        EXPECT_NEAR(r.surfaces[s].area, 1.0, 1e-12);
        EXPECT_GE(r.surfaces[s].paths, 4096);
        EXPECT_LE(r.surfaces[s].paths, 16384);
    }
    expectEverywhere(r, 2.0, 0.01);
    for (const ReferenceProbe& p : r.probes) {
        EXPECT_EQ(p.paths, 256);
        EXPECT_NEAR(glm::length(p.normal), 1.0, 1e-12);
        EXPECT_NEAR(glm::dot(p.normal, Vec3(0.5) - p.position), 0.5, 1e-12);  // on a face, facing the centre
    }
    // Closed: no cosine ray escapes or reaches the back of a face.
    EXPECT_EQ(counter(r, "rays_escaped"), 0);
    EXPECT_EQ(counter(r, "rays_back_face"), 0);
    EXPECT_GT(counter(r, "rays_total"), counter(r, "paths_total"));
    EXPECT_EQ(r.scene_name, "furnace_cube");
    EXPECT_EQ(r.provenance.at("method").get<std::string>(), r.method);
}

TEST(ReferencePathTracer, ClosedBoxWithHighReflectanceGivesEOverOneMinusRho) {
    // A 2 x 1 x 0.5 closed box (not a cube: the faces see each other unequally), rho = 0.8,
    // E = 1 everywhere: B = 1 / (1 - 0.8) = 5 at every point.
    const Scene scene = test::boxRoom(0.8, 1.0, 1.0, Vec3(2.0, 1.0, 0.5));
    PathTracerOptions options = smallOptions(7);
    options.probes_per_surface = 4;
    const Reference r = computeReference(scene, options, RunContext{});
    expectEverywhere(r, 5.0, 0.02);
    EXPECT_EQ(counter(r, "rays_escaped"), 0);
    EXPECT_EQ(counter(r, "paths_truncated"), 0);
}

TEST(ReferencePathTracer, CubeRoomConservesEnergy) {
    // Closed, uniform rho: sum_S A_S B_S = sum_S A_S E_S / (1 - rho), whatever B's shape.
    // (The scene's `expected` values are for one patch per face, not for the continuous room.)
    const Scene scene = loadScene(scenePath("cube_room/cube_room.json"));
    const Reference r = computeReference(scene, smallOptions(3), RunContext{});
    const double rho = 0.5;
    for (int c = 0; c < 3; ++c) {
        double power = 0.0, emitted = 0.0, variance = 0.0;
        for (std::size_t s = 0; s < scene.surfaces.size(); ++s) {
            const ReferenceSurface& out = r.surfaces[s];
            power += out.area * out.mean[c];                                         // sum A_S B_S
            emitted += out.area * scene.surfaces[s].emitted_radiosity[c];            // sum A_S E_S
            variance += out.area * out.area * out.standard_error[c] * out.standard_error[c];
        }
        EXPECT_NEAR(emitted, 1.0, 1e-12);
        EXPECT_NEAR(power, emitted / (1.0 - rho), 4.0 * std::sqrt(variance)) << "channel " << c;
        EXPECT_LT(std::sqrt(variance), 0.01 * power);
    }
    // The floor emits and reflects: more than its emission; the ceiling, farthest, least of all.
    EXPECT_GT(r.surfaces[0].mean.x, 1.0);
    for (std::size_t s = 2; s < 6; ++s) EXPECT_GT(r.surfaces[s].mean.x, r.surfaces[1].mean.x);
    EXPECT_EQ(counter(r, "rays_escaped"), 0);
}

TEST(ReferencePathTracer, NoReflectionMeansRadiosityIsEmissionWithoutPaths) {
    const Scene scene = test::boxRoom(0.0, 1.0, 0.0);
    const Reference r = computeReference(scene, smallOptions(), RunContext{});
    for (std::size_t s = 0; s < 6; ++s) {
        EXPECT_EQ(r.surfaces[s].mean, Rgb(s == 0 ? 1.0 : 0.0));
        EXPECT_EQ(r.surfaces[s].standard_error, Rgb(0.0));
        EXPECT_EQ(r.surfaces[s].paths, 0);
    }
    for (const ReferenceProbe& p : r.probes) {
        EXPECT_EQ(p.radiosity, Rgb(p.surface == 0 ? 1.0 : 0.0));
        EXPECT_EQ(p.paths, 0);
    }
    EXPECT_EQ(counter(r, "paths_total"), 0);
}

// toJson() without what may differ between equal results: the time and the thread count.
nlohmann::json withoutRunDetails(const Reference& r) {
    nlohmann::json json = r.toJson();
    json["provenance"].erase("time_s");
    json["provenance"].erase("threads");
    return json;
}

TEST(ReferencePathTracer, SameSeedSameBitsWhateverTheThreads) {
    const Scene scene = loadScene(scenePath("cornell_box/cornell_box.json"));
    PathTracerOptions options = smallOptions(11, 1);
    options.probes_per_surface = 4;
    options.min_paths_per_surface = 1024;  // a few rounds, so that the adaptive part is checked too
    options.max_paths_per_surface = 8192;
    options.target_relative_error = 0.02;
    const Reference one = computeReference(scene, options, RunContext{});
    options.threads = 2;
    const Reference two = computeReference(scene, options, RunContext{});
    EXPECT_EQ(withoutRunDetails(one).dump(), withoutRunDetails(two).dump());
    options.seed = 12;
    const Reference other = computeReference(scene, options, RunContext{});
    for (std::size_t s = 0; s < one.surfaces.size(); ++s) EXPECT_NE(one.surfaces[s].mean, other.surfaces[s].mean);
    EXPECT_NE(one.probes[0].position, other.probes[0].position);
}

TEST(ReferencePathTracer, CornellBoxIsSane) {
    const Scene scene = loadScene(scenePath("cornell_box/cornell_box.json"));
    PathTracerOptions options = smallOptions(5);
    options.probes_per_surface = 4;
    options.max_paths_per_surface = 4096;
    std::vector<double> fractions;
    RunContext context;
    context.progress = [&](const std::string& stage, double fraction) {
        EXPECT_EQ(stage, "reference");
        fractions.push_back(fraction);
    };
    const Reference r = computeReference(scene, options, context);
    ASSERT_EQ(r.surfaces.size(), scene.surfaces.size());
    for (std::size_t s = 0; s < r.surfaces.size(); ++s) {
        const ReferenceSurface& out = r.surfaces[s];
        for (int c = 0; c < 3; ++c) {
            EXPECT_TRUE(std::isfinite(out.mean[c]) && out.mean[c] > 0.0) << out.name;
            EXPECT_TRUE(std::isfinite(out.standard_error[c]) && out.standard_error[c] > 0.0) << out.name;
            EXPECT_GE(out.mean[c], scene.surfaces[s].emitted_radiosity[c]) << out.name;  // B = E + rho G >= E
        }
        if (out.name == "light") {
            EXPECT_GT(out.mean.x, scene.surfaces[s].emitted_radiosity.x);
        }
    }
    EXPECT_GT(counter(r, "rays_escaped"), 0);  // the box is open at the front
    ASSERT_FALSE(fractions.empty());
    EXPECT_EQ(fractions.back(), 1.0);
    for (std::size_t k = 1; k < fractions.size(); ++k) EXPECT_GE(fractions[k], fractions[k - 1]);
}

TEST(ReferencePathTracer, CancelStopsIt) {
    const Scene scene = loadScene(scenePath("cornell_box/cornell_box.json"));
    RunContext context;
    context.cancel.cancel();
    EXPECT_THROW(computeReference(scene, smallOptions(), context), Cancelled);
}

TEST(ReferencePathTracer, BadOptionsAreUserErrors) {
    const Scene scene = test::boxRoom(0.5, 1.0, 0.0);
    PathTracerOptions options = smallOptions();
    options.max_paths_per_surface = 10;
    EXPECT_THROW(computeReference(scene, options, RunContext{}), UserError);
}

class ReferenceFile : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("rad_reference_" + std::to_string(::getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }

    static Reference sample() {
        Reference r;
        r.scene_name = "box";
        r.scene_hash = "0123456789abcdef";
        r.method = "analytic";
        r.provenance = {{"method", "analytic"}, {"seed", 1}};
        r.surfaces.push_back({"floor", 1.0, Rgb(0.1, 1.0 / 3.0, 2e-300), Rgb(1e-17, 0.0, 0.125), 4096});
        r.surfaces.push_back({"ceiling", 2.5, Rgb(std::nextafter(1.0, 2.0)), Rgb(0.0), 0});
        r.probes.push_back({1, Vec3(0.1, 0.2, 0.3), Vec3(0.0, -1.0, 0.0), Rgb(0.7, 0.8, 0.9), Rgb(0.01), 256});
        return r;
    }

    void writeText(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

    // The UserError's text reading `file` (empty if none was thrown).
    static std::string readError(const fs::path& file) {
        try {
            readReference(file);
        } catch (const UserError& e) {
            return e.what();
        }
        return "";
    }

    fs::path dir_;
};

TEST_F(ReferenceFile, RoundTripIsExact) {
    const Reference r = sample();
    const fs::path file = dir_ / "reference.json";
    writeReference(file, r);
    EXPECT_FALSE(fs::exists(dir_ / "reference.json.partial"));
    const Reference back = readReference(file);
    EXPECT_EQ(back.toJson(), r.toJson());
    EXPECT_EQ(back.surfaces[0].mean, r.surfaces[0].mean);  // bit for bit
    EXPECT_EQ(back.surfaces[1].mean, r.surfaces[1].mean);
    EXPECT_EQ(back.probes[0].surface, 1);
    EXPECT_EQ(back.probes[0].paths, 256);
    EXPECT_EQ(back.toJson()["probes"][0]["surface"], "ceiling");  // probes name their surface
}

TEST_F(ReferenceFile, ComputedReferenceRoundTrips) {
    const Scene scene = test::boxRoom(0.5, 1.0, 0.0);
    PathTracerOptions options = smallOptions();
    options.max_paths_per_surface = 4096;
    options.probes_per_surface = 2;
    const Reference r = computeReference(scene, options, RunContext{});
    const fs::path file = dir_ / "computed.json";
    writeReference(file, r);
    EXPECT_EQ(readReference(file).toJson(), r.toJson());
}

TEST_F(ReferenceFile, BadFilesNameTheFile) {
    const fs::path missing = dir_ / "missing.json";
    EXPECT_NE(readError(missing).find(missing.string()), std::string::npos);

    const fs::path garbage = dir_ / "garbage.json";
    writeText(garbage, "{ \"schema_version\": 1, ");
    const std::string garbage_error = readError(garbage);
    EXPECT_NE(garbage_error.find(garbage.string()), std::string::npos) << garbage_error;

    nlohmann::json json = sample().toJson();
    json["surfaces"][0].erase("mean");
    const fs::path no_mean = dir_ / "no_mean.json";
    writeText(no_mean, json.dump());
    const std::string no_mean_error = readError(no_mean);
    EXPECT_NE(no_mean_error.find(no_mean.string() + ": surfaces[0].mean: missing"), std::string::npos) << no_mean_error;

    json = sample().toJson();
    json["probes"][0]["radiosity"] = {1.0, "two", 3.0};
    const fs::path ill_typed = dir_ / "ill_typed.json";
    writeText(ill_typed, json.dump());
    EXPECT_NE(readError(ill_typed).find("probes[0].radiosity"), std::string::npos);

    json = sample().toJson();
    json["probes"][0]["surface"] = "nowhere";
    const fs::path unknown_surface = dir_ / "unknown_surface.json";
    writeText(unknown_surface, json.dump());
    EXPECT_NE(readError(unknown_surface).find("nowhere"), std::string::npos);

    json = sample().toJson();
    json["schema_version"] = 3;
    const fs::path future = dir_ / "future.json";
    writeText(future, json.dump());
    EXPECT_NE(readError(future).find("schema_version"), std::string::npos);

    json = sample().toJson();
    json["surfaces"][1]["paths"] = -1;
    const fs::path negative = dir_ / "negative.json";
    writeText(negative, json.dump());
    EXPECT_NE(readError(negative).find("surfaces[1].paths"), std::string::npos);

    EXPECT_THROW(writeReference(dir_ / "no_such_folder" / "reference.json", sample()), UserError);
}

TEST_F(ReferenceFile, SceneHashFollowsTheFilesItNames) {
    const Scene cornell = loadScene(scenePath("cornell_box/cornell_box.json"));
    const std::string hash = hashScene(cornell);
    EXPECT_EQ(hash.size(), 16u);
    EXPECT_EQ(hash.find_first_not_of("0123456789abcdef"), std::string::npos);
    EXPECT_EQ(hashScene(cornell), hash);
    EXPECT_NE(hashScene(loadScene(scenePath("cube_room/cube_room.json"))), hash);
    EXPECT_EQ(defaultReferencePath(cornell), fs::path(scenePath("cornell_box")) / "reference.json");

    // A copy of the Cornell box: editing its MTL (named by the OBJ the JSON names) changes the hash.
    for (const char* name : {"cornell_box.json", "cornell_box.obj", "cornell_box.mtl"})
        fs::copy_file(scenePath(std::string("cornell_box/") + name), dir_ / name);
    Scene copy = cornell;
    copy.path = (dir_ / "cornell_box.json").string();
    const std::string copied = hashScene(copy);
    EXPECT_EQ(copied, hash);  // the same bytes
    std::ofstream(dir_ / "cornell_box.mtl", std::ios::app) << "# edited\n";
    EXPECT_NE(hashScene(copy), copied);
}

// Not run by default: the cost and the precision of a reference of the Cornell box with the
// default options (--gtest_also_run_disabled_tests --gtest_filter='*DISABLED_CornellDefault*').
TEST(ReferencePathTracer, DISABLED_CornellDefaultOptions) {
    const Scene scene = loadScene(scenePath("cornell_box/cornell_box.json"));
    const Reference r = computeReference(scene, PathTracerOptions{}, RunContext{});
    double worst = 0.0, probe_sum = 0.0;
    std::string worst_surface;
    for (const ReferenceSurface& s : r.surfaces)
        for (int c = 0; c < 3; ++c)
            if (s.mean[c] > 0.0 && s.standard_error[c] / s.mean[c] > worst) {
                worst = s.standard_error[c] / s.mean[c];
                worst_surface = s.name;
            }
    for (const ReferenceProbe& p : r.probes) {
        double relative = 0.0;
        for (int c = 0; c < 3; ++c) relative = std::max(relative, p.standard_error[c] / p.radiosity[c]);
        probe_sum += relative;
    }
    const double seconds = r.provenance.at("time_s").get<double>();
    const double rays = double(counter(r, "rays_total"));
    std::printf("time %.2f s, paths %ld, rays %.0f (%.2f Mrays/s), worst surface relative SE %.4f%% (%s), "
                "mean probe relative SE (worst channel) %.3f%%\n",
                seconds, counter(r, "paths_total"), rays, rays / seconds * 1e-6, 100.0 * worst, worst_surface.c_str(),
                100.0 * probe_sum / double(r.probes.size()));
    for (const ReferenceSurface& s : r.surfaces)
        std::printf("  %-12s paths %9ld  mean %.5f %.5f %.5f  rel SE %.4f%% %.4f%% %.4f%%\n", s.name.c_str(), s.paths,
                    s.mean.x, s.mean.y, s.mean.z, 100.0 * s.standard_error.x / s.mean.x,
                    100.0 * s.standard_error.y / s.mean.y, 100.0 * s.standard_error.z / s.mean.z);
}

}  // namespace
}  // namespace rad
