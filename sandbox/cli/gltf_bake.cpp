#include "cli/gltf_bake.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_map>

#include <glm/gtc/quaternion.hpp>
#include <tiny_gltf.h>

#include "lessons/render.h"

namespace fs = std::filesystem;

namespace rad::cli {

namespace {

constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// Appends `bytes` to the buffer as a new buffer view (4-byte aligned) and returns its index.
int addView(tinygltf::Model& model, const void* bytes, std::size_t size, int target) {
    auto& data = model.buffers[0].data;
    while (data.size() % 4 != 0) data.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = size;
    view.target = target;
    const auto* p = static_cast<const unsigned char*>(bytes);
    data.insert(data.end(), p, p + size);
    model.bufferViews.push_back(view);
    return int(model.bufferViews.size()) - 1;
}

int addAccessor(tinygltf::Model& model, int view, int component, int type, std::size_t count, bool normalized = false) {
    tinygltf::Accessor accessor;
    accessor.bufferView = view;
    accessor.componentType = component;
    accessor.type = type;
    accessor.count = count;
    accessor.normalized = normalized;
    model.accessors.push_back(accessor);
    return int(model.accessors.size()) - 1;
}

tinygltf::Value number(double v) { return tinygltf::Value(v); }
tinygltf::Value text(const std::string& s) { return tinygltf::Value(s); }

std::uint16_t toUnorm16(double linear) {
    return std::uint16_t(std::lround(std::clamp(linear, 0.0, 1.0) * 65535.0));
}

}  // namespace

double srgbDecode(double d) {
    d = std::clamp(d, 0.0, 1.0);
    return d <= 0.04045 ? d / 12.92 : std::pow((d + 0.055) / 1.055, 2.4);
}

double srgbEncode(double l) {
    l = std::clamp(l, 0.0, 1.0);
    return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
}

Baked bakeScene(const SolveFolder& solved, const DisplayChoice& display_choice, const std::vector<BakeFrame>& frames,
                const RunContext& context) {
    const Mesh& mesh = solved.mesh;
    const std::size_t n_frames = frames.size();
    Baked baked;
    baked.exposure = lessons::automaticExposure(mesh);
    baked.display = display_choice.entry->name;
    const double exposure = baked.exposure;

    // The display colour of every element corner in every frame: colour[frame][corner], the
    // corners numbered element by element.
    std::vector<std::size_t> first_corner(mesh.size() + 1, 0);
    for (std::size_t i = 0; i < mesh.size(); ++i) first_corner[i + 1] = first_corner[i] + mesh.elements[i].vertex_ids.size();
    std::vector<std::vector<std::array<std::uint16_t, 3>>> colour(n_frames);
    for (std::size_t f = 0; f < n_frames; ++f) {
        context.throwIfCancelled();
        std::unique_ptr<Display> display = display_choice.create();
        display->prepare(mesh, frames[f].radiosity, context);
        colour[f].resize(first_corner.back());
        for (std::size_t i = 0; i < mesh.size(); ++i) {
            const auto& ids = mesh.elements[i].vertex_ids;
            for (std::size_t k = 0; k < ids.size(); ++k) {
                const Vec3& p = mesh.points[std::size_t(ids[k])];
                const Rgb shown = lessons::toneMap(display->radiosityAt(long(i), p, displayKey(p)), exposure);
                colour[f][first_corner[i] + k] = {toUnorm16(srgbDecode(shown.r)), toUnorm16(srgbDecode(shown.g)),
                                                  toUnorm16(srgbDecode(shown.b))};
            }
        }
        context.report("export", double(f + 1) / double(n_frames));
    }

    // Per surface: merge corners (same point, same normal, same colour in every frame).
    std::vector<BakedSurface> geometry(mesh.surfaces.size());
    for (auto& g : geometry) g.colours.resize(n_frames);
    std::vector<std::unordered_map<int, std::vector<std::uint32_t>>> at_point(mesh.surfaces.size());
    std::vector<std::uint32_t> corner_vertex;
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Element& e = mesh.elements[i];
        const std::size_t s = std::size_t(e.surface);
        BakedSurface& g = geometry[s];
        const glm::vec3 normal = glm::normalize(glm::vec3(e.normal));
        corner_vertex.clear();
        for (std::size_t k = 0; k < e.vertex_ids.size(); ++k) {
            const std::size_t corner = first_corner[i] + k;
            std::uint32_t vertex = std::numeric_limits<std::uint32_t>::max();
            auto& candidates = at_point[s][e.vertex_ids[k]];
            for (std::uint32_t c : candidates) {
                bool same = g.normals[3 * c] == normal.x && g.normals[3 * c + 1] == normal.y && g.normals[3 * c + 2] == normal.z;
                for (std::size_t f = 0; same && f < n_frames; ++f)
                    for (int ch = 0; ch < 3; ++ch) same = same && g.colours[f][4 * c + ch] == colour[f][corner][ch];
                if (same) {
                    vertex = c;
                    break;
                }
            }
            if (vertex == std::numeric_limits<std::uint32_t>::max()) {
                vertex = std::uint32_t(g.positions.size() / 3);
                const Vec3& p = mesh.points[std::size_t(e.vertex_ids[k])];
                g.positions.insert(g.positions.end(), {float(p.x), float(p.y), float(p.z)});
                g.normals.insert(g.normals.end(), {normal.x, normal.y, normal.z});
                for (std::size_t f = 0; f < n_frames; ++f)
                    g.colours[f].insert(g.colours[f].end(), {colour[f][corner][0], colour[f][corner][1], colour[f][corner][2], 65535});
                candidates.push_back(vertex);
            }
            corner_vertex.push_back(vertex);
        }
        for (std::size_t k = 1; k + 1 < corner_vertex.size(); ++k) {
            g.indices.insert(g.indices.end(), {corner_vertex[0], corner_vertex[k], corner_vertex[k + 1]});
            g.triangle_element.push_back(std::uint32_t(i));
        }
    }
    for (std::size_t s = 0; s < mesh.surfaces.size(); ++s) {
        geometry[s].name = mesh.surfaces[s].name;
        if (!geometry[s].indices.empty()) baked.surfaces.push_back(std::move(geometry[s]));  // no element: nothing to draw
    }

    // The camera, and clipping planes around the scene seen from it (glTF forbids zfar 0,
    // which tinygltf writes for "infinite").
    baked.camera = solved.scene->camera ? *solved.scene->camera : lessons::defaultCamera(mesh);
    double diameter = 0.0, farthest = 0.0;
    for (const Vec3& p : mesh.points) {
        diameter = std::max(diameter, glm::length(p - mesh.points.front()));
        farthest = std::max(farthest, glm::length(p - baked.camera.position));
    }
    baked.near = std::max(1e-3 * diameter, 1e-6);
    baked.far = std::max(10.0 * farthest, 1e3 * baked.near);
    return baked;
}

void bakeGltf(tinygltf::Model& model, const SolveFolder& solved, const DisplayChoice& display_choice,
              const std::vector<BakeFrame>& frames, const RunContext& context, BakeStatistics& statistics) {
    const Baked baked = bakeScene(solved, display_choice, frames, context);
    const std::size_t n_frames = frames.size();

    // The model.
    model = tinygltf::Model();
    model.asset.version = "2.0";
    model.asset.generator = "radiosity export (radiosity sandbox), tinygltf";
    model.buffers.emplace_back();
    model.extensionsUsed = {"KHR_materials_unlit"};
    if (n_frames > 1) model.extensionsUsed.push_back("KHR_node_visibility");

    tinygltf::Material material;
    material.name = "baked radiosity (unlit)";
    material.pbrMetallicRoughness.baseColorFactor = {1.0, 1.0, 1.0, 1.0};
    material.pbrMetallicRoughness.metallicFactor = 0.0;
    material.pbrMetallicRoughness.roughnessFactor = 1.0;
    material.extensions["KHR_materials_unlit"] = tinygltf::Value(tinygltf::Value::Object());
    model.materials.push_back(material);

    // Shared geometry accessors per surface.
    struct SurfaceAccessors {
        int position = -1, normal = -1, indices = -1;
        std::vector<int> colour;
    };
    std::vector<SurfaceAccessors> accessors(baked.surfaces.size());
    for (std::size_t s = 0; s < baked.surfaces.size(); ++s) {
        const BakedSurface& g = baked.surfaces[s];
        const std::size_t vertices = g.positions.size() / 3;
        auto& a = accessors[s];
        a.position = addAccessor(model, addView(model, g.positions.data(), g.positions.size() * sizeof(float), kArrayBuffer),
                                 TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, vertices);
        std::vector<double> lo(3, std::numeric_limits<double>::infinity()), hi(3, -std::numeric_limits<double>::infinity());
        for (std::size_t v = 0; v < vertices; ++v)
            for (int c = 0; c < 3; ++c) {
                lo[std::size_t(c)] = std::min(lo[std::size_t(c)], double(g.positions[3 * v + std::size_t(c)]));
                hi[std::size_t(c)] = std::max(hi[std::size_t(c)], double(g.positions[3 * v + std::size_t(c)]));
            }
        model.accessors[std::size_t(a.position)].minValues = lo;
        model.accessors[std::size_t(a.position)].maxValues = hi;
        a.normal = addAccessor(model, addView(model, g.normals.data(), g.normals.size() * sizeof(float), kArrayBuffer),
                               TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, vertices);
        a.indices = addAccessor(model, addView(model, g.indices.data(), g.indices.size() * sizeof(std::uint32_t), kElementArrayBuffer),
                                TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, g.indices.size());
        statistics.geometry_bytes += (g.positions.size() + g.normals.size()) * sizeof(float) + g.indices.size() * sizeof(std::uint32_t);
        for (std::size_t f = 0; f < n_frames; ++f) {
            a.colour.push_back(addAccessor(model,
                                           addView(model, g.colours[f].data(), g.colours[f].size() * sizeof(std::uint16_t), kArrayBuffer),
                                           TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, vertices, true));
            statistics.colour_bytes += g.colours[f].size() * sizeof(std::uint16_t);
        }
        statistics.vertices += vertices;
        statistics.triangles += g.indices.size() / 3;
    }

    tinygltf::Scene scene;
    scene.name = solved.scene->name;
    for (std::size_t f = 0; f < n_frames; ++f) {
        tinygltf::Node frame;
        frame.name = frames[f].name;
        frame.extras = tinygltf::Value(tinygltf::Value::Object{{"iteration", tinygltf::Value(int(frames[f].iteration))}});
        if (n_frames > 1)
            frame.extensions["KHR_node_visibility"] =
                tinygltf::Value(tinygltf::Value::Object{{"visible", tinygltf::Value(f + 1 == n_frames)}});
        for (std::size_t s = 0; s < baked.surfaces.size(); ++s) {
            tinygltf::Primitive primitive;
            primitive.attributes["POSITION"] = accessors[s].position;
            primitive.attributes["NORMAL"] = accessors[s].normal;
            primitive.attributes["COLOR_0"] = accessors[s].colour[f];
            primitive.indices = accessors[s].indices;
            primitive.material = 0;
            primitive.mode = TINYGLTF_MODE_TRIANGLES;
            tinygltf::Mesh m;
            m.name = baked.surfaces[s].name;
            m.primitives.push_back(primitive);
            model.meshes.push_back(m);
            tinygltf::Node node;
            node.name = baked.surfaces[s].name;
            node.mesh = int(model.meshes.size()) - 1;
            model.nodes.push_back(node);
            frame.children.push_back(int(model.nodes.size()) - 1);
        }
        model.nodes.push_back(frame);
        scene.nodes.push_back(int(model.nodes.size()) - 1);
    }

    // The camera. A glTF camera looks down its node's -Z with +Y up: the node's rotation takes
    // (x, y, z) to (right, up, -forward).
    const Camera& camera = baked.camera;
    const glm::dvec3 forward = glm::normalize(camera.look_at - camera.position);
    const glm::dvec3 right = glm::normalize(glm::cross(forward, glm::dvec3(camera.up)));
    const glm::dvec3 up = glm::cross(right, forward);
    const glm::dquat rotation = glm::normalize(glm::quat_cast(glm::dmat3(right, up, -forward)));
    tinygltf::Camera gltf_camera;
    gltf_camera.name = "camera";
    gltf_camera.type = "perspective";
    gltf_camera.perspective.yfov = camera.vertical_fov_degrees * M_PI / 180.0;
    gltf_camera.perspective.znear = baked.near;
    gltf_camera.perspective.zfar = baked.far;
    model.cameras.push_back(gltf_camera);
    tinygltf::Node camera_node;
    camera_node.name = "camera";
    camera_node.camera = 0;
    camera_node.translation = {camera.position.x, camera.position.y, camera.position.z};
    camera_node.rotation = {rotation.x, rotation.y, rotation.z, rotation.w};
    model.nodes.push_back(camera_node);
    scene.nodes.push_back(int(model.nodes.size()) - 1);
    model.scenes.push_back(scene);
    model.defaultScene = 0;

    // What the colours are, for whoever reads the file.
    const nlohmann::json& run = solved.run;
    auto kernel = [&](const char* stage) {
        return run.contains("kernels") && run["kernels"].contains(stage) && run["kernels"][stage].contains("spec")
                   ? run["kernels"][stage]["spec"].get<std::string>()
                   : std::string();
    };
    tinygltf::Value::Array iterations;
    for (const BakeFrame& f : frames) iterations.push_back(tinygltf::Value(int(f.iteration)));
    model.asset.extras = tinygltf::Value(tinygltf::Value::Object{
        {"scene", text(solved.scene->path)},
        {"mesher", text(kernel("mesher"))},
        {"form_factors", text(kernel("form_factors"))},
        {"solver", text(kernel("solver"))},
        {"elements", tinygltf::Value(int(solved.mesh.size()))},
        {"display", text(display_choice.entry->name)},
        {"exposure", number(baked.exposure)},
        {"tone_map", text("COLOR_0 = sRGB decoding of d = (v / (1 + v))^(1/2.2), v = exposure * B, B (W/m^2) the display "
                          "kernel's radiosity at the vertex: `radiosity render`'s pixel value d, stored linear")},
        {"frames", tinygltf::Value(iterations)},
    });
    statistics.meshes = model.meshes.size();
    statistics.frames = n_frames;
}

void writeGltf(tinygltf::Model& model, const fs::path& file) {
    const bool binary = file.extension() == ".glb";
    const fs::path parent = file.has_parent_path() ? file.parent_path() : fs::path(".");
    const fs::path temporary = parent / (file.filename().string() + ".partial-" + std::to_string(::getpid()));
    const std::string stem = file.stem().string();
    fs::remove_all(temporary);
    std::error_code error;
    fs::create_directory(temporary, error);
    if (error) throw UserError(file.string() + ": cannot be written (" + error.message() + ")");
    const fs::path written = temporary / file.filename();
    const fs::path bin = temporary / (stem + ".bin");
    if (!binary) model.buffers[0].uri = stem + ".bin";
    tinygltf::TinyGLTF writer;
    const bool ok = writer.WriteGltfSceneToFile(&model, written.string(), false, binary, !binary, binary);
    if (!ok || !fs::exists(written) || (!binary && !fs::exists(bin))) {
        fs::remove_all(temporary);
        throw UserError(file.string() + ": cannot be written");
    }
    if (!binary) fs::rename(bin, parent / (stem + ".bin"), error);
    if (!error) fs::rename(written, file, error);
    fs::remove_all(temporary);
    if (error) throw UserError(file.string() + ": cannot be written (" + error.message() + ")");
}

void exportGltf(const fs::path& file, const SolveFolder& solved, const DisplayChoice& display,
                const std::vector<BakeFrame>& frames, const RunContext& context, BakeStatistics& statistics) {
    tinygltf::Model model;
    bakeGltf(model, solved, display, frames, context, statistics);
    writeGltf(model, file);
}

}  // namespace rad::cli
