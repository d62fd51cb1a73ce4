// `radiosity export` to glTF, read back with tinygltf and compared with the solve output read
// with VTK (solution.vtp, snapshots/*.vtp): every vertex's COLOR_0 is what `radiosity render`
// shows there (the display kernel's B, the render's exposure and tone map) within one 8-bit
// step; the frames of --iterations are the snapshots; bad input exits 2 with one line naming
// the file and leaves nothing behind. And the web page (FILE.html) in headless Chromium: the
// slider at iteration 1 and at the last, the screenshots checked (lit pixels, the red and the
// green wall, the first darker than the last) and kept in build/tests/export_page/.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <set>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>
#include <tiny_gltf.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>

#include "core/types.h"
#include "export/run_radiosity.h"
#include "io/output.h"
#include "lessons/render.h"
#include "scene/scene_loader.h"

namespace fs = std::filesystem;

namespace {

using rad::Element;
using rad::Mesh;
using rad::Rgb;
using rad::Surface;
using rad::Vec3;

const std::string kSource = RAD_SOURCE_DIR;

using Result = rad::test::CommandResult;
Result radiosity(const std::string& arguments) { return rad::test::runRadiosity(arguments); }

// sRGB encoding (IEC 61966-2-1) of a linear value: what a glTF viewer writes to the screen.
double srgbEncode(double l) { return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055; }

// A .vtp of the solve read with VTK: points, each polygon's corners and surface, the cell
// radiosity and the Gouraud vertex values (radiosity_smooth).
struct Vtp {
    std::vector<Vec3> points;
    std::vector<std::vector<long>> polygons;
    std::vector<int> surface;
    std::vector<Rgb> cell_radiosity, vertex_radiosity;
};

Vtp readVtp(const fs::path& file) {
    vtkNew<vtkXMLPolyDataReader> reader;
    reader->SetFileName(file.c_str());
    reader->Update();
    vtkPolyData* data = reader->GetOutput();
    Vtp out;
    for (vtkIdType p = 0; p < data->GetNumberOfPoints(); ++p) {
        double x[3];
        data->GetPoint(p, x);
        out.points.emplace_back(x[0], x[1], x[2]);
    }
    vtkNew<vtkIdList> ids;
    vtkCellArray* polys = data->GetPolys();
    polys->InitTraversal();
    while (polys->GetNextCell(ids)) {
        std::vector<long> corners;
        for (vtkIdType k = 0; k < ids->GetNumberOfIds(); ++k) corners.push_back(long(ids->GetId(k)));
        out.polygons.push_back(corners);
    }
    vtkDataArray* surface = data->GetCellData()->GetArray("surface");
    vtkDataArray* cell = data->GetCellData()->GetArray("radiosity");
    vtkDataArray* smooth = data->GetPointData()->GetArray("radiosity_smooth");
    if (!surface || !cell || !smooth) return out;
    for (vtkIdType i = 0; i < surface->GetNumberOfTuples(); ++i) {
        out.surface.push_back(int(surface->GetTuple1(i)));
        const double* b = cell->GetTuple3(i);
        out.cell_radiosity.emplace_back(b[0], b[1], b[2]);
    }
    for (vtkIdType p = 0; p < smooth->GetNumberOfTuples(); ++p) {
        const double* b = smooth->GetTuple3(p);
        out.vertex_radiosity.emplace_back(b[0], b[1], b[2]);
    }
    return out;
}

// The exposure of `radiosity render` for the solve's mesh, from elements.csv's own numbers.
double renderExposure(const fs::path& folder) {
    Mesh mesh;
    for (const auto& row : rad::readCsvRows(folder / "elements.csv")) {
        Element e;
        e.area = std::stod(row.at("area"));
        e.reflectance = Rgb(std::stod(row.at("rho_r")), std::stod(row.at("rho_g")), std::stod(row.at("rho_b")));
        e.emission = Rgb(std::stod(row.at("emission_r")), std::stod(row.at("emission_g")), std::stod(row.at("emission_b")));
        mesh.elements.push_back(e);
    }
    return rad::lessons::automaticExposure(mesh);
}

// COLOR_0 of one primitive as linear RGB.
std::vector<Rgb> colours(const tinygltf::Model& model, int accessor_index) {
    const tinygltf::Accessor& a = model.accessors[std::size_t(accessor_index)];
    const tinygltf::BufferView& v = model.bufferViews[std::size_t(a.bufferView)];
    const unsigned char* base = model.buffers[std::size_t(v.buffer)].data.data() + v.byteOffset + a.byteOffset;
    EXPECT_EQ(a.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
    EXPECT_EQ(a.type, TINYGLTF_TYPE_VEC4);
    EXPECT_TRUE(a.normalized);
    std::vector<Rgb> out;
    for (std::size_t k = 0; k < a.count; ++k) {
        std::uint16_t c[4];
        std::memcpy(c, base + 8 * k, sizeof c);
        EXPECT_EQ(c[3], 65535);
        out.emplace_back(c[0] / 65535.0, c[1] / 65535.0, c[2] / 65535.0);
    }
    return out;
}

std::vector<Vec3> positions(const tinygltf::Model& model, int accessor_index) {
    const tinygltf::Accessor& a = model.accessors[std::size_t(accessor_index)];
    const tinygltf::BufferView& v = model.bufferViews[std::size_t(a.bufferView)];
    const unsigned char* base = model.buffers[std::size_t(v.buffer)].data.data() + v.byteOffset + a.byteOffset;
    EXPECT_EQ(a.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
    std::vector<Vec3> out;
    for (std::size_t k = 0; k < a.count; ++k) {
        float p[3];
        std::memcpy(p, base + 12 * k, sizeof p);
        out.emplace_back(p[0], p[1], p[2]);
    }
    return out;
}

tinygltf::Model load(const fs::path& file) {
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    std::string error, warning;
    const bool ok = file.extension() == ".glb" ? loader.LoadBinaryFromFile(&model, &error, &warning, file.string())
                                               : loader.LoadASCIIFromFile(&model, &error, &warning, file.string());
    EXPECT_TRUE(ok) << error;
    EXPECT_EQ(warning, "");
    return model;
}

// The frame nodes (every root node with children), by name.
std::vector<const tinygltf::Node*> frames(const tinygltf::Model& model) {
    std::vector<const tinygltf::Node*> out;
    for (int n : model.scenes.at(0).nodes)
        if (!model.nodes[std::size_t(n)].children.empty()) out.push_back(&model.nodes[std::size_t(n)]);
    return out;
}

// How a frame's vertex colours compare with the solve's: for every vertex of every surface
// mesh, `expected(surface, point)` lists the radiosities the solve shows there (one for
// Gouraud, the touching elements' for flat); the vertex's sRGB-encoded COLOR_0 must be within
// one 8-bit step of the tone-mapped value of one of them. Returns the vertices checked, and
// checks that every corner of the solve's mesh is some vertex.
using Expected = std::function<std::vector<Rgb>(int surface, long point)>;
std::size_t compareFrame(const tinygltf::Model& model, const tinygltf::Node& frame, const Vtp& vtp,
                         const std::vector<std::string>& surface_names, double exposure, const Expected& expected) {
    // The solve's corners of each surface by exact float position (the glb stores floats), each
    // with the normal of its polygon: a block's faces have points of their own at its edges.
    struct Corner {
        long point;
        Vec3 normal;
    };
    std::map<std::string, std::map<std::array<float, 3>, std::vector<Corner>>> corners_at;
    std::map<std::string, std::set<long>> all;
    for (std::size_t i = 0; i < vtp.polygons.size(); ++i) {
        const auto& c = vtp.polygons[i];
        const Vec3 normal = glm::normalize(glm::cross(vtp.points[std::size_t(c[1])] - vtp.points[std::size_t(c[0])],
                                                      vtp.points[std::size_t(c[2])] - vtp.points[std::size_t(c[0])]));
        const std::string& name = surface_names.at(std::size_t(vtp.surface[i]));
        for (long p : c) {
            const Vec3& x = vtp.points[std::size_t(p)];
            corners_at[name][{float(x.x), float(x.y), float(x.z)}].push_back({p, normal});
            all[name].insert(p);
        }
    }
    std::size_t checked = 0, corners = 0;
    double worst = 0.0;
    for (const auto& named : all) corners += named.second.size();
    std::map<std::string, std::set<long>> seen;
    for (int child : frame.children) {
        const tinygltf::Node& node = model.nodes[std::size_t(child)];
        const tinygltf::Mesh& mesh = model.meshes.at(std::size_t(node.mesh));
        EXPECT_EQ(mesh.name, node.name);
        const auto surface_it = std::find(surface_names.begin(), surface_names.end(), mesh.name);
        EXPECT_NE(surface_it, surface_names.end()) << mesh.name << " is not a surface of the scene";
        if (surface_it == surface_names.end()) continue;
        const int surface = int(surface_it - surface_names.begin());
        const tinygltf::Primitive& primitive = mesh.primitives.at(0);
        const std::vector<Vec3> at = positions(model, primitive.attributes.at("POSITION"));
        const std::vector<Vec3> normal = positions(model, primitive.attributes.at("NORMAL"));
        const std::vector<Rgb> colour = colours(model, primitive.attributes.at("COLOR_0"));
        EXPECT_EQ(at.size(), colour.size());
        EXPECT_EQ(at.size(), normal.size());
        for (std::size_t v = 0; v < at.size(); ++v) {
            const auto found = corners_at[mesh.name].find({float(at[v].x), float(at[v].y), float(at[v].z)});
            EXPECT_NE(found, corners_at[mesh.name].end()) << mesh.name << " vertex " << v << " is no point of the solve";
            if (found == corners_at[mesh.name].end()) continue;
            double best = 1e300;
            long best_point = -1;
            for (const Corner& corner : found->second) {
                if (glm::dot(corner.normal, normal[v]) < 0.999) continue;  // another face's point here
                for (const Rgb& b : expected(surface, corner.point)) {
                    const Rgb shown = rad::lessons::toneMap(b, exposure);  // what `radiosity render` shows
                    double d = 0.0;
                    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(255.0 * srgbEncode(colour[v][c]) - 255.0 * shown[c]));
                    if (d < best) best = d, best_point = corner.point;
                }
            }
            if (best_point >= 0) seen[mesh.name].insert(best_point);
            worst = std::max(worst, best);
            EXPECT_LE(best, 1.0) << mesh.name << " vertex " << v << ": COLOR_0 is " << best << " 8-bit steps off";
            ++checked;
        }
    }
    std::size_t covered = 0;
    for (const auto& named : seen) covered += named.second.size();
    EXPECT_EQ(covered, corners) << "every corner of the solve's mesh is a vertex of the glb";
    std::cout << "[ compared ] " << frame.name << ": " << checked << " vertices, worst " << worst << " 8-bit steps\n";
    return checked;
}

class GltfExport : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = fs::temp_directory_path() / ("rad_gltf_export_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        solved_ = dir_ / "solved";
        const Result r = radiosity("solve " + kSource + "/scenes/cornell_box/cornell_box.json --mesher uniform:max_edge=0.1 "
                                   "--snapshots --out " + solved_.string() + " --quiet");
        ASSERT_EQ(r.status, 0) << r.output;
        for (const Surface& s : rad::loadScene(kSource + "/scenes/cornell_box/cornell_box.json").surfaces)
            surfaces_.push_back(s.name);
        exposure_ = renderExposure(solved_);
    }
    static void TearDownTestSuite() { fs::remove_all(dir_); }
    static fs::path dir_, solved_;
    static std::vector<std::string> surfaces_;
    static double exposure_;
};
fs::path GltfExport::dir_, GltfExport::solved_;
std::vector<std::string> GltfExport::surfaces_;
double GltfExport::exposure_ = 0.0;

TEST_F(GltfExport, GouraudColoursAreWhatRenderShows) {
    const fs::path glb = dir_ / "gouraud.glb";
    const Result r = radiosity("export " + solved_.string() + " " + glb.string());
    ASSERT_EQ(r.status, 0) << r.output;
    const tinygltf::Model model = load(glb);
    EXPECT_EQ(model.asset.version, "2.0");
    ASSERT_TRUE(model.asset.extras.Has("exposure"));
    EXPECT_NEAR(model.asset.extras.Get("exposure").GetNumberAsDouble(), exposure_, 1e-12 * exposure_);
    EXPECT_EQ(model.asset.extras.Get("display").Get<std::string>(), "gouraud");
    ASSERT_EQ(frames(model).size(), 1u);
    EXPECT_EQ(frames(model)[0]->name, "solution");
    EXPECT_EQ(frames(model)[0]->children.size(), surfaces_.size());  // one mesh per surface
    ASSERT_EQ(model.materials.size(), 1u);
    EXPECT_EQ(model.materials[0].extensions.count("KHR_materials_unlit"), 1u);
    const Vtp vtp = readVtp(solved_ / "solution.vtp");
    const std::size_t checked = compareFrame(model, *frames(model)[0], vtp, surfaces_, exposure_,
                                             [&](int, long p) { return std::vector<Rgb>{vtp.vertex_radiosity[std::size_t(p)]}; });
    EXPECT_GT(checked, 100u);
    // The camera is the scene's: at its position, looking at its look-at point down -Z.
    const rad::Scene scene = rad::loadScene(kSource + "/scenes/cornell_box/cornell_box.json");
    ASSERT_TRUE(scene.camera.has_value());
    const auto camera_node = std::find_if(model.nodes.begin(), model.nodes.end(), [](const auto& n) { return n.camera >= 0; });
    ASSERT_NE(camera_node, model.nodes.end());
    EXPECT_NEAR(camera_node->translation[0], scene.camera->position.x, 1e-12);
    EXPECT_NEAR(camera_node->translation[2], scene.camera->position.z, 1e-12);
    const glm::dquat q(camera_node->rotation[3], camera_node->rotation[0], camera_node->rotation[1], camera_node->rotation[2]);
    const glm::dvec3 looking = q * glm::dvec3(0, 0, -1);
    const glm::dvec3 forward = glm::normalize(scene.camera->look_at - scene.camera->position);
    EXPECT_NEAR(glm::dot(looking, forward), 1.0, 1e-9);
    EXPECT_NEAR(model.cameras.at(0).perspective.yfov, scene.camera->vertical_fov_degrees * M_PI / 180.0, 1e-12);
    EXPECT_NE(r.output.find("bytes per element per frame"), std::string::npos) << r.output;
}

TEST_F(GltfExport, FlatColoursAreTheElementsValues) {
    const fs::path glb = dir_ / "flat.glb";
    const Result r = radiosity("export " + solved_.string() + " " + glb.string() + " --display flat --quiet");
    ASSERT_EQ(r.status, 0) << r.output;
    const tinygltf::Model model = load(glb);
    EXPECT_EQ(model.asset.extras.Get("display").Get<std::string>(), "flat");
    const Vtp vtp = readVtp(solved_ / "solution.vtp");
    // A point's candidates: the B of every element of its surface that has it as a corner.
    std::map<std::pair<int, long>, std::vector<Rgb>> touching;
    for (std::size_t i = 0; i < vtp.polygons.size(); ++i)
        for (long p : vtp.polygons[i]) touching[{vtp.surface[i], p}].push_back(vtp.cell_radiosity[i]);
    compareFrame(model, *frames(model)[0], vtp, surfaces_, exposure_,
                 [&](int surface, long p) { return touching[{surface, p}]; });
}

TEST_F(GltfExport, IterationsAreTheSnapshotsHiddenButTheLast) {
    const fs::path gltf = dir_ / "series.gltf";
    const Result r = radiosity("export " + solved_.string() + " " + gltf.string() + " --iterations all --quiet");
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_TRUE(fs::exists(dir_ / "series.bin"));
    const tinygltf::Model model = load(gltf);
    std::vector<std::pair<long, fs::path>> snapshots;
    for (const auto& entry : fs::directory_iterator(solved_ / "snapshots")) {
        const std::string name = entry.path().stem().string();  // iteration_NNNNNN
        snapshots.emplace_back(std::stol(name.substr(10)), entry.path());
    }
    std::sort(snapshots.begin(), snapshots.end());
    ASSERT_GE(snapshots.size(), 3u);
    const auto nodes = frames(model);
    ASSERT_EQ(nodes.size(), snapshots.size());
    EXPECT_NE(std::find(model.extensionsUsed.begin(), model.extensionsUsed.end(), "KHR_node_visibility"),
              model.extensionsUsed.end());
    for (std::size_t f = 0; f < nodes.size(); ++f) {
        EXPECT_EQ(nodes[f]->name, "iteration " + std::to_string(snapshots[f].first));
        EXPECT_EQ(nodes[f]->extras.Get("iteration").GetNumberAsInt(), snapshots[f].first);
        ASSERT_EQ(nodes[f]->extensions.count("KHR_node_visibility"), 1u);
        EXPECT_EQ(nodes[f]->extensions.at("KHR_node_visibility").Get("visible").Get<bool>(), f + 1 == nodes.size());
        const Vtp vtp = readVtp(snapshots[f].second);
        compareFrame(model, *nodes[f], vtp, surfaces_, exposure_,
                     [&](int, long p) { return std::vector<Rgb>{vtp.vertex_radiosity[std::size_t(p)]}; });
    }
    // Iteration 0 (B = E) is darker than the last.
    auto mean = [&](const tinygltf::Node& frame) {
        double sum = 0.0;
        std::size_t n = 0;
        for (int child : frame.children)
            for (const Rgb& c : colours(model, model.meshes[std::size_t(model.nodes[std::size_t(child)].mesh)].primitives[0].attributes.at("COLOR_0")))
                sum += c.r + c.g + c.b, ++n;
        return sum / double(n);
    };
    EXPECT_LT(mean(*nodes.front()), mean(*nodes.back()));
    // A chosen subset, in order; the frames share positions (only COLOR_0 differs).
    const fs::path some = dir_ / "some.glb";
    const long last = snapshots.back().first;
    ASSERT_EQ(radiosity("export " + solved_.string() + " " + some.string() + " --iterations " + std::to_string(last) + ",1 --quiet").status, 0);
    const tinygltf::Model two = load(some);
    ASSERT_EQ(frames(two).size(), 2u);
    EXPECT_EQ(frames(two)[0]->name, "iteration 1");
    EXPECT_EQ(frames(two)[1]->name, "iteration " + std::to_string(last));
    const auto& m0 = two.meshes[std::size_t(two.nodes[std::size_t(frames(two)[0]->children[0])].mesh)].primitives[0];
    const auto& m1 = two.meshes[std::size_t(two.nodes[std::size_t(frames(two)[1]->children[0])].mesh)].primitives[0];
    EXPECT_EQ(m0.attributes.at("POSITION"), m1.attributes.at("POSITION"));
    EXPECT_NE(m0.attributes.at("COLOR_0"), m1.attributes.at("COLOR_0"));
}

// Bad input: exit 2, one line naming the file, and no file (nor a temporary) left behind.
TEST_F(GltfExport, BadInputIsOneLineAndLeavesNothing) {
    auto refused = [&](const std::string& arguments, const std::string& names) {
        const Result r = radiosity(arguments);
        EXPECT_EQ(r.status, 2) << arguments << "\n" << r.output;
        EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
        EXPECT_NE(r.output.find(names), std::string::npos) << r.output;
    };
    const fs::path bad = dir_ / "bad";
    fs::create_directories(bad);
    refused("export " + (dir_ / "missing").string() + " " + (bad / "a.glb").string(), (dir_ / "missing").string());
    refused("export " + bad.string() + " " + (bad / "a.glb").string(), "run.json");
    refused("export " + solved_.string() + " " + (bad / "a.obj").string(), "a.obj");
    refused("export " + solved_.string() + " " + (bad / "no/such/a.glb").string(), "no/such");
    refused("export " + solved_.string() + " " + (bad / "a.glb").string() + " --iterations 999999", "iteration 999999");
    refused("export " + solved_.string() + " " + (bad / "a.glb").string() + " --iterations x", "'x'");
    refused("export " + solved_.string() + " " + (bad / "a.glb").string() + " --display nosuch", "nosuch");
    // A solve without snapshots: --iterations names the missing folder.
    const fs::path plain = dir_ / "plain";
    ASSERT_EQ(radiosity("solve " + kSource + "/scenes/cube_room/cube_room.json --mesher none --out " + plain.string() + " --quiet").status, 0);
    refused("export " + plain.string() + " " + (bad / "a.glb").string() + " --iterations all", (plain / "snapshots").string());
    // elements.csv of another mesh.
    const fs::path broken = dir_ / "broken";
    fs::copy(plain, broken, fs::copy_options::recursive);
    { std::ofstream(broken / "elements.csv") << "id,surface,area\n0,floor,1\n"; }
    refused("export " + broken.string() + " " + (bad / "a.glb").string(), "elements.csv");
    EXPECT_TRUE(fs::is_empty(bad)) << "nothing is left half-written";
    // An unwritable target leaves nothing either.
    fs::create_directories(bad / "taken.glb");
    refused("export " + plain.string() + " " + (bad / "taken.glb").string(), "taken.glb");
    fs::remove(bad / "taken.glb");
    EXPECT_TRUE(fs::is_empty(bad));
}

// ---- The web page (FILE.html) in headless Chromium --------------------------------------------

// Chromium, headless, on the page at URL fragment `fragment`: a screenshot (WxH 1000x640) or, with
// dump_dom, the DOM after the scripts ran (on stdout). Returns the exit status.
int chromium(const fs::path& page, const std::string& fragment, const fs::path& screenshot, const fs::path& dom = {}) {
    std::string command = "timeout 120 chromium --headless --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader "
                          "--window-size=1000,640 --virtual-time-budget=3000 --hide-scrollbars ";
    command += dom.empty() ? "--screenshot=" + screenshot.string() : std::string("--dump-dom");
    command += " 'file://" + fs::absolute(page).string() + "#" + fragment + "'";
    command += dom.empty() ? " >/dev/null 2>&1" : " 2>/dev/null >" + dom.string();
    const int raw = std::system(command.c_str());
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

struct Shot {
    int width = 0, height = 0;
    std::vector<unsigned char> rgb;
};
Shot readShot(const fs::path& file) {
    Shot s;
    int channels = 0;
    unsigned char* data = stbi_load(file.c_str(), &s.width, &s.height, &channels, 3);
    if (data) {
        s.rgb.assign(data, data + std::size_t(s.width) * std::size_t(s.height) * 3);
        stbi_image_free(data);
    }
    return s;
}

// What the scene view (the page's left part: the side panel is 360 px wide) shows.
struct ViewPixels {
    double lit = 0.0, red = 0.0, green = 0.0;  // fractions of the view's pixels
    double mean_luminance = 0.0;               // 0..255
};
ViewPixels viewPixels(const Shot& s) {
    ViewPixels out;
    const int width = s.width - 360;
    std::size_t n = 0;
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < width; ++x) {
            const unsigned char* p = &s.rgb[3 * (std::size_t(y) * std::size_t(s.width) + std::size_t(x))];
            const double r = p[0], g = p[1], b = p[2], luminance = 0.2126 * r + 0.7152 * g + 0.0722 * b;
            out.lit += luminance > 40.0;
            out.red += r > 60.0 && r > 1.6 * g && r > 1.6 * b;
            out.green += g > 50.0 && g > 1.3 * r && g > 1.3 * b;
            out.mean_luminance += luminance;
            ++n;
        }
    out.lit /= double(n), out.red /= double(n), out.green /= double(n), out.mean_luminance /= double(n);
    return out;
}

TEST_F(GltfExport, WebPageSliderInHeadlessChromium) {
    ASSERT_EQ(std::system("command -v chromium >/dev/null"), 0) << "chromium is not installed (.ci/install-deps installs it)";
    const fs::path shots = fs::path(RAD_BINARY_DIR) / "tests" / "export_page";  // kept, to be looked at
    fs::create_directories(shots);
    for (const std::string lang : {"en", "cs"}) {
        const fs::path page = shots / ("cornell_box_" + lang + ".html");
        const Result r = radiosity("export " + solved_.string() + " " + page.string() + " --lang " + lang);
        ASSERT_EQ(r.status, 0) << r.output;
        // Self-contained: no URL the page would load (three.js is inlined).
        std::ifstream in(page);
        std::stringstream text;
        text << in.rdbuf();
        const std::string html = text.str();
        EXPECT_EQ(html.find("<script src"), std::string::npos);
        EXPECT_EQ(html.find("<link"), std::string::npos);
        EXPECT_NE(html.find("REVISION = '170'"), std::string::npos) << "three.js r170 inlined";
        // The screenshots in English (Chromium takes seconds to start: the Czech page's text is
        // checked in its DOM, and its screenshots are the docs').
        if (lang == "en") {
            const fs::path first = shots / ("cornell_box_" + lang + "_iteration_1.png");
            const fs::path last = shots / ("cornell_box_" + lang + "_iteration_last.png");
            ASSERT_EQ(chromium(page, "iteration=1", first), 0);
            ASSERT_EQ(chromium(page, "iteration=last", last), 0);
            const ViewPixels a = viewPixels(readShot(first)), b = viewPixels(readShot(last));
            std::cout << "[ page " << lang << " ] iteration 1: lit " << a.lit << ", red " << a.red << ", green " << a.green
                      << ", mean luminance " << a.mean_luminance << "; last: lit " << b.lit << ", red " << b.red << ", green "
                      << b.green << ", mean luminance " << b.mean_luminance << "\n";
            EXPECT_GT(a.lit, 0.3);
            EXPECT_GT(b.lit, 0.6);
            for (const ViewPixels& v : {a, b}) {
                EXPECT_GT(v.red, 0.05) << "the red wall shows";
                EXPECT_GT(v.green, 0.05) << "the green wall shows";
            }
            EXPECT_LT(a.mean_luminance, b.mean_luminance - 10.0) << "iteration 1 is darker than the last";
        }
        // The DOM after the scripts: the slider is where the fragment put it, and the text is the language's.
        const fs::path dom = shots / ("cornell_box_" + lang + "_dom.html");
        // The mouse left of the middle, halfway up: the red wall, its B red.
        ASSERT_EQ(chromium(page, "iteration=1&pick=0.15,0.5", {}, dom), 0);
        std::ifstream dom_in(dom);
        std::stringstream dom_text;
        dom_text << dom_in.rdbuf();
        EXPECT_NE(dom_text.str().find("data-ready=\"1\""), std::string::npos) << "a frame was drawn";
        EXPECT_NE(dom_text.str().find("data-iteration=\"1\""), std::string::npos);
        EXPECT_NE(dom_text.str().find(lang == "cs" ? "Iterace 1 (2 z " : "Iteration 1 (2 of "), std::string::npos);
        const std::string shown = dom_text.str();
        const std::size_t hover = shown.find("<b>red_wall</b>)<br>B = (");
        ASSERT_NE(hover, std::string::npos) << "the element under the mouse, on the red wall, with its B";
        double red = 0, green = 0, blue = 0;
        ASSERT_EQ(std::sscanf(shown.c_str() + hover + 25, "%lf, %lf, %lf", &red, &green, &blue), 3);
        EXPECT_GT(red, 1.5 * green) << "the red wall's B is red";
        std::cout << "[ page " << lang << " ] under the mouse: " << shown.substr(hover + 3, shown.find(')', hover + 25) - hover - 2) << "\n";
        const std::size_t at = dom_text.str().find("data-first-frame-ms=\"");
        ASSERT_NE(at, std::string::npos);
        std::cout << "[ page " << lang << " ] first frame " << std::stol(dom_text.str().substr(at + 21)) << " ms after the script started\n";
    }
}

// The lecture figure's page: Gauss-Seidel one row at a time (A) beside Southwell (B), one slider
// and one orbit for both; at iteration 2 Southwell's pane is the brighter (it has shot the
// light; Gauss-Seidel has gathered into a few rows).
TEST_F(GltfExport, ComparePageSideBySideInHeadlessChromium) {
    const fs::path gauss_seidel = dir_ / "gauss_seidel";
    ASSERT_EQ(radiosity("solve " + kSource + "/scenes/cornell_box/cornell_box.json --mesher uniform:max_edge=0.1 "
                        "--solver gauss_seidel:step=row,max_iterations=8 --snapshot-every 1 --out " + gauss_seidel.string() + " --quiet")
                  .status,
              0);
    const fs::path shots = fs::path(RAD_BINARY_DIR) / "tests" / "export_page";
    fs::create_directories(shots);
    const fs::path page = shots / "compare.html";
    const Result r = radiosity("export " + gauss_seidel.string() + " " + page.string() + " --compare " + solved_.string() +
                               " --iterations 1,2,4 --quiet");
    ASSERT_EQ(r.status, 0) << r.output;
    const fs::path shot = shots / "compare_iteration_2.png";
    ASSERT_EQ(chromium(page, "iteration=2", shot), 0);
    const Shot s = readShot(shot);
    ASSERT_GT(s.width, 400);
    // The two panes share the view's width (the side panel is 360 px): A left, B right.
    const int half = (s.width - 360) / 2;
    double a = 0.0, b = 0.0;
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < 2 * half; ++x) {
            const unsigned char* p = &s.rgb[3 * (std::size_t(y) * std::size_t(s.width) + std::size_t(x))];
            (x < half ? a : b) += 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
        }
    a /= double(half) * s.height, b /= double(half) * s.height;
    std::cout << "[ compare page ] iteration 2: mean luminance A (gauss_seidel row) " << a << ", B (southwell) " << b << "\n";
    EXPECT_LT(a + 10.0, b) << "progressive radiosity is the brighter early";
    EXPECT_GT(b, 30.0);
    // Refused: --compare for a glb.
    EXPECT_EQ(radiosity("export " + gauss_seidel.string() + " " + (dir_ / "x.glb").string() + " --compare " + solved_.string()).status, 2);
    EXPECT_FALSE(fs::exists(dir_ / "x.glb"));
}

// The page measures its own frame rate: #benchmark=120 draws 120 frames of a full orbit, each
// finished (a pixel read back), timed with the wall clock; Chromium's software WebGL here. The
// target (>= 30 fps at 4k elements, issue 27) is a speed target: bench_export judges it (98 fps
// on a quiet machine, 21.8 here beside the asan test suite).
TEST_F(GltfExport, WebPageOrbitFrameRateAt4kElements) {
    const fs::path solved = dir_ / "four_k";
    ASSERT_EQ(radiosity("solve " + kSource + "/scenes/cornell_box/cornell_box.json --mesher uniform:max_edge=0.027 "
                        "--solver stochastic_jacobi --out " + solved.string() + " --quiet")
                  .status,
              0);
    const fs::path page = dir_ / "four_k.html", dom = dir_ / "four_k_dom.html";
    ASSERT_EQ(radiosity("export " + solved.string() + " " + page.string() + " --quiet").status, 0);
    const std::string command = "timeout 120 chromium --headless --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader "
                                "--window-size=1000,640 --dump-dom 'file://" + page.string() + "#benchmark=120' 2>/dev/null >" +
                                dom.string();
    ASSERT_EQ(std::system(command.c_str()), 0);
    std::ifstream in(dom);
    std::stringstream text;
    text << in.rdbuf();
    const std::size_t at = text.str().find("data-fps=\"");
    ASSERT_NE(at, std::string::npos) << "the page measured no frame rate";
    const double fps = std::stod(text.str().substr(at + 10));
    const long elements = nlohmann::json::parse(std::ifstream(solved / "run.json")).value("elements", 0L);
    std::cout << "[ page ] orbiting " << elements << " elements: " << fps << " fps\n";
    EXPECT_GT(elements, 3900);
    EXPECT_GT(fps, 0.0);  // frames were drawn and timed
}

}  // namespace
