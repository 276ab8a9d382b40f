#!/usr/bin/env python3
"""How to read a scene written by `phong-oracle export SCENE --json` (standard library only).

    python3 scripts/read_scene_json.py SCENE.json     # prints a short summary

A starting point for renderer authors; the format is described in docs/scene-json.md and
docs/scene.schema.json.
"""
import json
import sys


def mat_vec(m, v):
    """Row-major 4x4 matrix m times the column vector v (4 numbers)."""
    return [sum(m[r][c] * v[c] for c in range(4)) for r in range(4)]


def to_raster(camera, p):
    """World point p -> raster (x right, y down, origin at the image's top-left corner).
    Only valid for points between the near and far planes (clip w > 0)."""
    view = mat_vec(camera["view_matrix"], p + [1.0])         # gluLookAt: world -> view
    clip = mat_vec(camera["projection_matrix"], view)        # OpenGL clip space
    ndc = [clip[0] / clip[3], clip[1] / clip[3], clip[2] / clip[3], 1.0]
    raster = mat_vec(camera["viewport_matrix"], ndc)         # NDC -> pixels
    return raster[0], raster[1], -view[2]                    # x, y, view depth


if len(sys.argv) != 2:
    sys.exit("usage: read_scene_json.py SCENE.json")
scene = json.load(open(sys.argv[1]))
assert scene["format"] == "phong-oracle-scene" and scene["version"] == 1
cam, render = scene["camera"], scene["render"]
print(f"{scene['source']}: {cam['width']} x {cam['height']} {cam['projection']} camera at "
      f"{cam['eye']}, {render['samples_per_pixel']} spp, {render['specular']} specular")
for light in scene["lights"]:                # point: position (+ attenuation or None);
    where = light.get("position", light.get("direction"))  # directional: travel direction
    print(f"  {light['kind']} light {where}, intensity {light['intensity']}")
for i, tri in enumerate(scene["triangles"]):
    mat = scene["materials"][tri["material"]]   # ka, kd, ks per channel; exponent n
    # normals: unit vertex normals, [0, 0, 0] where a vertex has none; face_normal is None
    # for a triangle of zero area (it draws nothing).
    x, y, depth = to_raster(cam, tri["positions"][0])
    print(f"  triangle {i}: {tri['shading']}, material {mat['name']} (kd {mat['kd']}), "
          f"first vertex at raster ({x:.3f}, {y:.3f}), depth {depth:.3f}")
