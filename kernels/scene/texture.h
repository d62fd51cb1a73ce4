// Diffuse textures (an MTL file's map_Kd): reading the image, and the reflectance of an
// element as the texture's mean over its area.
//
// Radiosity has one reflectance per element, so a texture enters as its average: an element
// cut from a textured polygon gets
//     rho_e = Kd * (1 / A_e) * integral over the element of T(uv(x)) dA(x)
// (Kd times the texture, as the MTL format defines map_Kd). uv(x) interpolates the polygon's
// per-vertex texture coordinates linearly on the fan of triangles (0, k, k + 1) that a
// renderer would triangulate it into. Texels are constant squares (no filtering), repeated
// outside [0, 1) (wrap); v = 0 is the image's bottom row. The integral is estimated at the
// centroids of n^2 equal-area sub-triangles of each of the element's fan triangles, n from
// the element's size in texels (about 8 samples across a texel, 8 <= n <= 128), so an
// element inside one texel gets exactly that texel's colour.
//
// 8-bit image values are sRGB-encoded, as painted textures are: each channel c in [0, 1] is
// decoded to linear reflectance by c / 12.92 (c <= 0.04045), ((c + 0.055) / 1.055)^2.4
// above (IEC 61966-2-1).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/types.h"

namespace rad {

// Reads PNG, JPEG, TGA, BMP or PPM/PGM (stb_image) as linear RGB. Throws UserError
// "PATH: cannot read texture (REASON)" when the file cannot be read or decoded.
std::shared_ptr<const Texture> readTexture(const std::string& path);

// The decoded linear value of an 8-bit sRGB channel value (0..255).
double srgbToLinear(int value);

// The texel under texture coordinates (u, v): nearest texel, repeating.
Rgb textureAt(const Texture& texture, const glm::dvec2& uv);

// The reflectance of an element with these corners (counter-clockwise, on `polygon`'s
// plane): the surface's reflectance, times the texture's mean over the element when the
// surface has a texture and the polygon has texture coordinates.
Rgb elementReflectance(const Surface& surface, const InputPolygon& polygon, const std::vector<Vec3>& corners);

}  // namespace rad
