// Scene loading: Wavefront OBJ (+ MTL) files and JSON scene files into a rad::Scene.
//
// Every problem with the input is a UserError with ONE line of text, "FILE:LINE: what is
// wrong", or "FILE: what is wrong" where no line applies. Things the loader repairs on its
// own (a non-planar face split into triangles, faces without a material) become
// Scene::warnings, each naming the file and line too.
//
// ---- Polygons (both formats) -------------------------------------------------------------
// Polygons are one-sided and face where their counter-clockwise vertex order points
// (right-hand rule). For each input polygon the loader
//   * rejects non-finite coordinates,
//   * removes repeated consecutive vertices (also the last one repeating the first),
//   * rejects it if fewer than 3 distinct vertices are left or its area is zero,
//   * splits it into triangles, with a warning, if it is not planar (nonPlanarity() above
//     1e-5 of its diameter; past the first 10 such faces one more warning counts the rest),
//   * splits a planar non-convex polygon into triangles by ear clipping (no warning).
// Every resulting InputPolygon keeps the file and line of the face it came from.
//
// ---- OBJ + MTL -----------------------------------------------------------------------------
// Read with tinyobjloader. The surface of a face is its group name (`g`), else its object
// name (`o`; a new `o` ends the current group), else "default". A surface name used with
// several materials becomes one Surface per (name, material): the first material met keeps
// the plain name, the others are called "name/material" ("name/default" for faces that
// have no material). From the MTL: `Kd` r g b is the diffuse reflectance (each channel in
// [0, 1]); `Ke` r g b is the emitted RADIANCE, as in path-tracing OBJ files, so
// Surface::emitted_radiosity = pi * Ke. A material without Kd gets 0.5 grey (warning).
// Faces before any `usemtl` get Kd = 0.5 grey and no emission, with one warning.
// `usemtl` of a material that no `mtllib` defines, or a missing `mtllib` file, is an
// error. `l` and `p` elements are ignored with a warning, and so are vertex colours
// (`v x y z r g b`). OBJ and MTL files are text: a control character other than tab on a
// line (a NUL byte, binary data) is an error naming that line. Only regular files are read
// (not folders, devices or FIFOs).
// As exporters write them: tabs separate like spaces; CRLF ends lines; a line ending in `\`
// goes on in the next (messages name its first line); indices may be negative (relative to
// the last vertex, vt or vn so far); `o`, `g` and `s` come in any order (a new `o` ends the
// group, `g` alone returns to the object's name, `s` changes nothing); every file listed on
// an `mtllib` line is read (several lines add up; a name with spaces is the whole rest of
// the line when that is a file).
// What radiosity cannot simulate is reported, once per material used (a warning naming the
// MTL line): Ks above zero and its Ns; d < 1, Tr > 0 and then Ni; illum >= 3; map_Kd
// options. A material with Kd 0 0 0 and a Ks above zero gets a warning that it will be
// black. `map_Kd FILE` (PNG, JPEG, TGA, BMP, PPM; relative to the MTL file) multiplies Kd:
// each element gets Kd times the texture's mean over its area (scene/texture.h), on faces
// that give texture coordinates (v/vt); a texture that cannot be read leaves Kd (warning).
// (The packaged tinyobjloader stores float; positions, Kd and Ke are re-read in double by
// a small line scanner that also supplies the line numbers for messages.)
//
// ---- JSON scene files ----------------------------------------------------------------------
// One object. Unknown keys anywhere are errors that list the valid keys; duplicate keys
// are errors; syntax errors give the line.
//   {
//     "description": "what the scene shows and what is known exactly about it",  (optional)
//     "obj": "relative/path.obj",        -- geometry and materials from an OBJ file,
//                                           relative to the JSON file's folder
//     "materials": { "MTLNAME": {...} }, -- (only with obj) overrides by MTL name: any of
//                                           reflectance, emitted_radiance, emitted_radiosity
//                                           (rules as for a surface; at least one)
//     "textures": false,                 -- (only with obj; default true) Kd alone, map_Kd not read
//     "units": "mm",                     -- (optional) the unit of the coordinates: m, cm, mm,
//                                           in or ft, for reports (metresPerUnit below)
//     "surfaces": [                      -- surfaces listed inline; with obj, added to the
//                                           OBJ's (e.g. a light), names unique over both
//       { "name": "floor",                         (required, unique, non-empty)
//         "reflectance": [0.5, 0.5, 0.5],          (required; a number means grey; [0, 1])
//         "emitted_radiance": [1, 1, 1],           (optional, >= 0: B_e = pi * this)
//         "emitted_radiosity": 1,                  (optional, >= 0: B_e itself)
//                                                   -- never both of these two
//         "polygons": [ [[x,y,z], [x,y,z], [x,y,z], ...], ... ] }   (required, non-empty)
//     ],
//     "camera": {                                  (optional)
//       "position": [x,y,z], "look_at": [x,y,z],   (required)
//       "up": [0,1,0],                             (optional, default +y)
//       "vertical_fov_degrees": 39.3 },            (optional, default 40, in (0, 180))
//     "pipeline": {                                (optional; each entry optional)
//       "mesher": SPEC, "form_factors": SPEC, "solver": SPEC }
//   }
// SPEC is a string "NAME" or "NAME:key=value,key=value", or an object
// {"kernel": "NAME", "key": value, ...} whose values are numbers, booleans or single words;
// the object form is turned into the string form, keys in file order:
// {"kernel": "uniform", "max_edge": 0.05} -> "uniform:max_edge=0.05".
//
// Scene::name is the file stem of the path given, Scene::path the path given (for a JSON
// file that references an OBJ: the JSON file's; the polygons' `where` name the OBJ file).
#pragma once

#include <string>
#include <vector>

#include "core/types.h"

namespace rad {

// Loads a .obj (with its .mtl) or a .json scene; throws UserError on bad input.
Scene loadScene(const std::string& path);

// Metres in one scene unit as a scene file may declare it ("m" 1, "cm" 0.01, "mm" 0.001,
// "in" 0.0254, "ft" 0.3048); 0 for anything else. An area of A units^2 is A * m^2 square
// metres, so a power in W (radiosity in W/m^2 times area) is B * A * m^2.
double metresPerUnit(const std::string& units);

namespace scene_detail {

// Shared by the OBJ and the JSON readers (scene_loader.cpp).
// Checks, cleans and (if needed) triangulates one input polygon, appending the result to
// scene.polygons; throws UserError naming `where` for a degenerate polygon.
// `texcoords`: one (u, v) per vertex, or empty; they follow their vertices through the clean-up.
void addInputPolygon(Scene& scene, std::vector<Vec3> vertices, int surface,
                     const SourceLocation& where, std::vector<glm::dvec2> texcoords = {});
// The whole file as text; UserError "PATH: cannot open file" if it cannot be read.
std::string readTextFile(const std::string& path);
// "FILE:LINE: what" (or "FILE: what" for line 0) as a UserError; control characters in
// it (from file names or quoted input) are written as escapes, so it stays one line.
[[noreturn]] void fail(const SourceLocation& where, const std::string& what);
// `text` with newlines, tabs and other control characters as \n, \t, \xHH.
std::string printable(const std::string& text);
// A regular file that can be opened for reading (not a folder, device or FIFO).
bool isReadableFile(const std::string& path);
// The folder part of a path ("" for none), and joining a relative path onto a folder.
std::string directoryOf(const std::string& path);
std::string joinPath(const std::string& folder, const std::string& relative);
// The file stem: "scenes/a/box.obj" -> "box".
std::string fileStem(const std::string& path);

// Which material each surface of an OBJ scene came from (for a JSON scene's "materials").
struct ObjMaterials {
    std::vector<std::string> of_surface;  // per Scene::surfaces entry; "" for faces without usemtl
    std::vector<std::string> defined;     // every material the mtllib files define, sorted
};
// textures = false: map_Kd is not read, every surface has its Kd alone.
Scene loadObjScene(const std::string& path, ObjMaterials* materials = nullptr, bool textures = true);  // obj_loader.cpp
Scene loadJsonScene(const std::string& path);  // json_scene.cpp

}  // namespace scene_detail
}  // namespace rad
