#!/usr/bin/env python3
"""Writes the hard-case scenes of scenes/hard/ (issue 5). Run from anywhere:
    python3 scenes/hard/make_hard_scenes.py
Each scene gets a description (what is hard, what is known exactly) and an "expected"
block with the exact values the stability suite (tests/test_stability.cpp) checks."""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
F_OPPOSED_UNIT = 0.1998248957   # unit squares at distance 1 (Howell C-11)
F_ADJACENT_UNIT = 0.2000437761  # unit squares sharing an edge (Howell C-14)
ROOM = {"floor": 1.0909090981, "ceiling": 0.1817458261, "wall": 0.1818362689}  # rho 0.5, floor E = 1


def opposed_rectangles(a, b, c):
    """Howell C-11: identical a x b rectangles directly opposed at distance c."""
    x, y = a / c, b / c
    sx, sy = math.sqrt(1 + x * x), math.sqrt(1 + y * y)
    value = (0.5 * math.log((1 + x * x) * (1 + y * y) / (1 + x * x + y * y))
             + x * sy * math.atan(x / sy) + y * sx * math.atan(y / sx)
             - x * math.atan(x) - y * math.atan(y))
    return 2.0 / (math.pi * x * y) * value


def cross(u, v):
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def facing(points, normal):
    """The polygon, reordered if needed so its counter-clockwise order faces `normal`."""
    n = [0.0, 0.0, 0.0]
    for i in range(1, len(points) - 1):
        c = cross([points[i][k] - points[0][k] for k in range(3)],
                  [points[i + 1][k] - points[0][k] for k in range(3)])
        n = [n[k] + c[k] for k in range(3)]
    dot = sum(n[k] * normal[k] for k in range(3))
    assert dot != 0.0, points
    return points if dot > 0 else list(reversed(points))


def rect(axis, level, lo, hi, normal_sign):
    """Axis-aligned rectangle on the plane coordinate[axis] = level, spanning lo..hi in the
    two other axes, facing +axis (normal_sign 1) or -axis (-1)."""
    u, v = [k for k in range(3) if k != axis]
    corners = []
    for a, b in ((lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])):
        p = [0.0, 0.0, 0.0]
        p[axis], p[u], p[v] = level, a, b
        corners.append(p)
    normal = [0.0, 0.0, 0.0]
    normal[axis] = normal_sign
    return facing(corners, normal)


def cube_faces(size=1.0):
    """Inward faces of the cube [0, size]^3: floor (y = 0), ceiling, and four walls."""
    s = size
    return {
        "floor": [rect(1, 0.0, (0, 0), (s, s), 1)],
        "ceiling": [rect(1, s, (0, 0), (s, s), -1)],
        "wall": [rect(0, 0.0, (0, 0), (s, s), 1), rect(0, s, (0, 0), (s, s), -1),
                 rect(2, 0.0, (0, 0), (s, s), 1), rect(2, s, (0, 0), (s, s), -1)],
    }


def surface(name, polygons, rho, radiosity=None):
    out = {"name": name, "reflectance": rho, "polygons": polygons}
    if radiosity:
        out["emitted_radiosity"] = radiosity
    return out


def write(name, description, surfaces, mesher="none", expected=None):
    scene = {"description": description, "surfaces": surfaces,
             "pipeline": {"mesher": mesher, "form_factors": "exact", "solver": "direct"}}
    if expected:
        scene["expected"] = expected
    with open(os.path.join(HERE, name + ".json"), "w") as out:
        json.dump(scene, out, indent=1)
        out.write("\n")


def transformed(faces, scale=1.0, offset=0.0):
    return {k: [[[scale * c + offset for c in p] for p in poly] for poly in polys] for k, polys in faces.items()}


def cube_room(faces, rho=0.5, floor_e=1.0, ceiling_e=None):
    out = [surface("floor", faces["floor"], rho, floor_e),
           surface("ceiling", faces["ceiling"], rho, ceiling_e),
           surface("wall", faces["wall"], rho)]
    return out


def main():
    room_expected = {"radiosity": dict(ROOM),
                     "form_factors": [{"from": "floor", "to": "ceiling", "value": F_OPPOSED_UNIT},
                                      {"from": "floor", "to": "wall", "value": 4 * F_ADJACENT_UNIT}]}

    # Perpendicular squares sharing an edge, meshed finely.
    write("edge_squares_fine",
          "Perpendicular unit squares sharing an edge, each meshed 16 x 16: the form-factor kernel is "
          "singular along the shared edge (pairs of elements touching it). Exact: F floor->wall = 0.2000437761 "
          "summed over elements, for any mesh.",
          [surface("floor", [rect(1, 0.0, (0, 0), (1, 1), 1)], 0.5, 1.0),
           surface("wall", [rect(0, 0.0, (0, 0), (1, 1), 1)], 0.5)],
          mesher="uniform:max_edge=0.0625",
          expected={"form_factors": [{"from": "floor", "to": "wall", "value": F_ADJACENT_UNIT},
                                     {"from": "wall", "to": "floor", "value": F_ADJACENT_UNIT}]})

    # Parallel plates almost touching.
    for tag, gap in (("1e-3", 1e-3), ("1e-5", 1e-5)):
        f = opposed_rectangles(1.0, 1.0, gap)
        b1 = 1.0 / (1.0 - 0.25 * f * f)
        write("near_plates_" + tag,
              "Unit squares facing each other at a gap of %g of their size: nearly all power crosses, "
              "cancellation in closed forms and near-singular kernels. Exact (Howell C-11): F = %.12g; one patch "
              "each, E = (1, 0), rho = 0.5: B1 = %.12g, B2 = %.12g." % (gap, f, b1, 0.5 * f * b1),
              [surface("bottom", [rect(1, 0.0, (0, 0), (1, 1), 1)], 0.5, 1.0),
               surface("top", [rect(1, gap, (0, 0), (1, 1), -1)], 0.5)],
              expected={"radiosity": {"bottom": b1, "top": 0.5 * f * b1},
                        "form_factors": [{"from": "bottom", "to": "top", "value": f}]})

    # Slivers: the floor of a furnace cube cut into triangles of aspect 1e3 and 1e5.
    faces = cube_faces()
    sliver_floor = [facing([[0, 0, 0], [0, 0, 1], [1e-3, 0, 1]], [0, 1, 0]),
                    facing([[0, 0, 0], [1e-3, 0, 1], [1e-3 + 1e-5, 0, 1]], [0, 1, 0]),
                    facing([[0, 0, 0], [1e-3 + 1e-5, 0, 1], [1, 0, 1], [1, 0, 0]], [0, 1, 0])]
    write("slivers",
          "A furnace cube (every face emits 1, rho = 0.5) whose floor is cut into slivers of aspect ratio 1e3 and "
          "1e5 and one big quad: thin elements break point sampling and rasterisation. Exact: B = 2 on every "
          "element; F floor->ceiling = 0.1998248957.",
          [surface("floor", sliver_floor, 0.5, 1.0), surface("ceiling", faces["ceiling"], 0.5, 1.0),
           surface("wall", faces["wall"], 0.5, 1.0)],
          expected={"radiosity": {"floor": 2.0, "ceiling": 2.0, "wall": 2.0},
                    "form_factors": [{"from": "floor", "to": "ceiling", "value": F_OPPOSED_UNIT}]})

    # Tiny element beside huge ones (area ratio 1e8).
    t = 1e-4
    tiny_floor = [rect(1, 0.0, (0, 0), (t, t), 1), rect(1, 0.0, (t, 0), (1, t), 1), rect(1, 0.0, (0, t), (1, 1), 1)]
    write("tiny_beside_huge",
          "A furnace cube whose floor holds a 1e-4 x 1e-4 element (area 1e-8 of a wall): huge dynamic range of "
          "areas and form factors. Exact: B = 2 everywhere (the tiny element too); F floor->ceiling = 0.1998248957.",
          [surface("tiny", tiny_floor[:1], 0.5, 1.0), surface("floor", tiny_floor[1:], 0.5, 1.0),
           surface("ceiling", faces["ceiling"], 0.5, 1.0), surface("wall", faces["wall"], 0.5, 1.0)],
          expected={"radiosity": {"tiny": 2.0, "floor": 2.0, "ceiling": 2.0, "wall": 2.0}})

    # Tiny squares far apart: the closed form C-11 returns 0 here.
    a = 1e-4
    f_tiny = a * a / math.pi * (1.0 - 2.0 * a * a / 3.0)
    write("tiny_far",
          "Two 1e-4 x 1e-4 squares facing each other at distance 1: the closed form C-11 loses all precision in "
          "double (returns 0). Exact: F = a^2/(pi c^2) (1 - 2a^2/3c^2 + ...) = %.12g; E = (1, 0), rho 0.5: "
          "B1 = 1 to 1e-17, B2 = 0.5 F." % f_tiny,
          [surface("bottom", [rect(1, 0.0, (0, 0), (a, a), 1)], 0.5, 1.0),
           surface("top", [rect(1, 1.0, (0, 0), (a, a), -1)], 0.5)],
          expected={"radiosity": {"bottom": 1.0, "top": 0.5 * f_tiny},
                    "form_factors": [{"from": "bottom", "to": "top", "value": f_tiny}]})

    # Furnaces near rho = 1.
    for tag, rho in (("0999", 0.999), ("09999", 0.9999)):
        b = 1.0 / (1.0 - rho)
        write("furnace_rho_" + tag,
              "Closed unit cube, every face emits 1, rho = %g: the spectral radius of rho F is %g, so iterative "
              "solvers need ln(tol)/ln(rho) sweeps and every row-sum error is amplified by 1/(1 - rho) = %g. "
              "Exact: B = %g." % (rho, rho, b, b),
              [surface("room", faces["floor"] + faces["ceiling"] + faces["wall"], rho, 1.0)],
              expected={"radiosity": {"room": b}})

    # Two emitters 1e9 apart.
    big = 1e9
    write("emitters_1e9_apart",
          "Cube room, rho = 0.5, the floor emits 1e9 and the ceiling 1: dynamic range 1e9 in one solution (by "
          "linearity, the cube-room values superposed). Exact: floor = 1e9 * 1.0909090981 + 0.1817458261, ceiling "
          "= 1e9 * 0.1817458261 + 1.0909090981, walls = (1e9 + 1) * 0.1818362689.",
          cube_room(faces, 0.5, big, 1.0),
          expected={"radiosity": {"floor": big * ROOM["floor"] + ROOM["ceiling"],
                                  "ceiling": big * ROOM["ceiling"] + ROOM["floor"],
                                  "wall": (big + 1.0) * ROOM["wall"]}})

    # Coplanar touching elements and back-to-back elements.
    write("coplanar_and_back_to_back",
          "An emitter (y = 1, facing down, rho 0) over two coplanar squares touching along an edge (y = 0, facing "
          "up), and aside two squares back to back (y = 0.5, one facing up, one down). Exact: F between the "
          "coplanar squares = 0 and between the back-to-back squares = 0, both ways.",
          [surface("emitter", [rect(1, 1.0, (-1, 0), (1, 1), -1)], 0.0, 1.0),
           surface("left", [rect(1, 0.0, (-1, 0), (0, 1), 1)], 0.5),
           surface("right", [rect(1, 0.0, (0, 0), (1, 1), 1)], 0.5),
           surface("back_up", [rect(1, 0.5, (3, 0), (4, 1), 1)], 0.5),
           surface("back_down", [rect(1, 0.5, (3, 0), (4, 1), -1)], 0.5)],
          expected={"form_factors": [{"from": "left", "to": "right", "value": 0.0},
                                     {"from": "right", "to": "left", "value": 0.0},
                                     {"from": "back_up", "to": "back_down", "value": 0.0},
                                     {"from": "back_down", "to": "back_up", "value": 0.0}]})

    # T-junctions.
    tj_floor = [rect(1, 0.0, (0, 0), (0.5, 1), 1), rect(1, 0.0, (0.5, 0), (1, 0.5), 1),
                rect(1, 0.0, (0.5, 0.5), (1, 1), 1)]
    write("t_junctions",
          "A furnace cube (E = 1, rho = 0.5) whose floor is three rectangles meshed with max_edge 0.4: the left "
          "one is cut in thirds along the shared edge, the right ones in quarters, so the meshes do not conform "
          "(T-junctions). Exact: B = 2 everywhere; F floor->ceiling = 0.1998248957.",
          [surface("floor", tj_floor, 0.5, 1.0), surface("ceiling", faces["ceiling"], 0.5, 1.0),
           surface("wall", faces["wall"], 0.5, 1.0)],
          mesher="uniform:max_edge=0.4",
          expected={"radiosity": {"floor": 2.0, "ceiling": 2.0, "wall": 2.0},
                    "form_factors": [{"from": "floor", "to": "ceiling", "value": F_OPPOSED_UNIT}]})

    # Far from the origin, and scaled down.
    write("far_from_origin",
          "The cube room (rho 0.5, the floor emits 1) moved 1e6 units from the origin: single-precision ray "
          "tracers and careless differences lose digits. Exact: the cube-room values.",
          cube_room(transformed(faces, 1.0, 1e6)), expected=room_expected)
    write("scaled_down",
          "The cube room scaled down to 1e-6 units: form factors are scale-free, so the cube-room values hold; "
          "absolute epsilons break. Exact: the cube-room values.",
          cube_room(transformed(faces, 1e-6, 0.0)), expected=room_expected)

    # rho = 0 everywhere; a single emitter alone.
    write("no_reflection",
          "The cube room with rho = 0 everywhere: nothing is reflected, so B = E exactly (floor 1, the rest 0), "
          "whatever the form factors.",
          cube_room(faces, 0.0, 1.0),
          expected={"radiosity": {"floor": 1.0, "ceiling": 0.0, "wall": 0.0},
                    "form_factors": [{"from": "floor", "to": "ceiling", "value": F_OPPOSED_UNIT}]})
    write("single_emitter",
          "One emitting unit square alone (rho 0.5): it sees nothing, so B = E = 1 and its form-factor row is 0.",
          [surface("emitter", [rect(1, 0.0, (0, 0), (1, 1), 1)], 0.5, 1.0)],
          expected={"radiosity": {"emitter": 1.0}})


if __name__ == "__main__":
    main()
