// Diffuse textures: stb_image reads the file (compiled here, static, so that it cannot clash
// with another copy in a program); the element's mean texture colour. See texture.h.
#include "scene/texture.h"

#include <algorithm>
#include <cmath>

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_FAILURE_USERMSG
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#endif
#include <stb/stb_image.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#include "core/errors.h"
#include "core/geometry.h"
#include "scene/scene_loader.h"

namespace rad {

double srgbToLinear(int value) {
    const double c = double(value) / 255.0;
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);  // IEC 61966-2-1
}

std::shared_ptr<const Texture> readTexture(const std::string& path) {
    // Read the bytes ourselves: the same checks (a folder, a device) as for scene files.
    const std::string bytes = scene_detail::readTextFile(path);
    int width = 0, height = 0, channels = 0;
    stbi_uc* pixels = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()), int(bytes.size()),
                                            &width, &height, &channels, 3);
    if (!pixels) scene_detail::fail({path, 0}, std::string("cannot read texture (") + stbi_failure_reason() + ")");
    auto texture = std::make_shared<Texture>();
    texture->file = path;
    texture->width = width;
    texture->height = height;
    texture->texels.resize(std::size_t(width) * std::size_t(height));
    double table[256];
    for (int k = 0; k < 256; ++k) table[k] = srgbToLinear(k);
    for (std::size_t i = 0; i < texture->texels.size(); ++i)
        texture->texels[i] = Rgb(table[pixels[3 * i]], table[pixels[3 * i + 1]], table[pixels[3 * i + 2]]);
    stbi_image_free(pixels);
    return texture;
}

Rgb textureAt(const Texture& texture, const glm::dvec2& uv) {
    // Repeat: the fractional part; v = 0 at the bottom row, image row 0 at the top.
    const double u = uv.x - std::floor(uv.x), v = uv.y - std::floor(uv.y);
    const int i = std::min(texture.width - 1, int(u * texture.width));
    const int j = std::min(texture.height - 1, int((1.0 - v) * texture.height));
    return texture.texels[std::size_t(j) * std::size_t(texture.width) + std::size_t(i)];
}

namespace {

// uv(x) on polygon P: linear on the fan triangle (0, k, k + 1) that holds x (barycentric
// coordinates by areas projected on the polygon's normal n).
glm::dvec2 uvAt(const InputPolygon& p, const Vec3& n, const Vec3& x) {
    const auto& v = p.vertices;
    glm::dvec2 best{0.0};
    double best_min = -INFINITY;
    for (std::size_t k = 1; k + 1 < v.size(); ++k) {
        const Vec3 &a = v[0], &b = v[k], &c = v[k + 1];
        const double whole = glm::dot(glm::cross(b - a, c - a), n);
        const double la = glm::dot(glm::cross(b - x, c - x), n) / whole;
        const double lb = glm::dot(glm::cross(c - x, a - x), n) / whole;
        const double lc = 1.0 - la - lb;
        const double least = std::min({la, lb, lc});
        if (least > best_min) {
            best_min = least;
            best = la * p.texcoords[0] + lb * p.texcoords[k] + lc * p.texcoords[k + 1];
        }
        if (least >= -1e-12) break;  // inside this triangle
    }
    return best;
}

}  // namespace

Rgb elementReflectance(const Surface& surface, const InputPolygon& polygon, const std::vector<Vec3>& corners) {
    if (!surface.texture || polygon.texcoords.size() != polygon.vertices.size() || corners.size() < 3)
        return surface.reflectance;
    const Texture& texture = *surface.texture;
    const Vec3 n = polygonUnitNormal(polygon.vertices);
    const double texel_area = 1.0 / (double(texture.width) * double(texture.height));  // in uv units
    Rgb sum{0.0};
    double area = 0.0;
    for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
        const Vec3 &a = corners[0], &b = corners[k], &c = corners[k + 1];
        const double triangle = 0.5 * glm::length(glm::cross(b - a, c - a));
        if (!(triangle > 0.0)) continue;
        // How many texels the triangle covers sets the sampling: about 8 samples across one.
        const glm::dvec2 ua = uvAt(polygon, n, a), ub = uvAt(polygon, n, b), uc = uvAt(polygon, n, c);
        const glm::dvec2 e1 = ub - ua, e2 = uc - ua;
        const double texels = 0.5 * std::abs(e1.x * e2.y - e1.y * e2.x) / texel_area;
        const int s = std::clamp(int(std::ceil(8.0 * std::sqrt(texels))), 8, 128);
        // The centroids of the s^2 equal-area sub-triangles of the barycentric grid:
        // upright ones at (i + 1/3, j + 1/3) / s, inverted ones at (i + 2/3, j + 2/3) / s.
        Rgb local{0.0};
        for (int j = 0; j < s; ++j)
            for (int i = 0; i + j < s; ++i) {
                const auto sample = [&](double bi, double bj) {
                    const Vec3 x = a + (b - a) * (bi / s) + (c - a) * (bj / s);
                    local += textureAt(texture, uvAt(polygon, n, x));
                };
                sample(i + 1.0 / 3.0, j + 1.0 / 3.0);
                if (i + j + 1 < s) sample(i + 2.0 / 3.0, j + 2.0 / 3.0);
            }
        sum += local * (triangle / (double(s) * double(s)));  // each sample: 1/s^2 of the triangle
        area += triangle;
    }
    if (!(area > 0.0)) return surface.reflectance;
    return surface.reflectance * (sum / area);  // rho_e = Kd * mean texture over the element
}

}  // namespace rad
