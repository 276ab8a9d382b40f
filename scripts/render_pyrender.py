"""Render a phong-oracle scene with pyrender on Mesa (EGL, llvmpipe) and our own GLSL shaders.

    render_pyrender.py SCENE.toml -o OUT.exr [--mode flat|gouraud|phong] [--msaa 0|4]
                       [--manifest OUT.json]

Writes OUT.exr (RGBA f32 linear; A = 1 where covered, 0 on the background) and OUT.depth.exr
(Y f32: view-space depth, the distance along the camera's -Z axis, 0 on the background).

What is patched in pyrender 0.1.45 (see scripts/README.md):
- The main framebuffer: RGBA32F colour and DEPTH_COMPONENT32F depth instead of RGBA8 / 24-bit,
  with --msaa samples (default 0: one sample per pixel, at the pixel centre; pyrender's own
  choice is 4, which averages edge pixels). Colour is read back as GL_FLOAT, so the image holds
  the shader's f32 result unquantized (pyrender itself reads 8-bit).
- Shaders: scripts/shaders/mesh.vert + mesh.frag (+ lighting.glsl pasted into both) replace
  pyrender's PBR ones through ShaderProgramCache(shader_dir=...). Our uniforms (material,
  lights, modes) are set per primitive by a wrapper around Renderer._bind_and_draw_primitive.
- No culling (materials are doubleSided), as SPEC section 3.

Shading modes (SPEC section 5): flat = lighting in the vertex shader, passed through a `flat`
varying, so OpenGL's provoking-vertex rule (the LAST vertex, GL_LAST_VERTEX_CONVENTION) picks
the colour: with `flat_color = "provoking_vertex"` that vertex's position and normal are used;
with `flat_color = "centroid"` every vertex carries its triangle's centroid and face normal, so
the result is SPEC's default flat. Gouraud = per-vertex colours (clamped per vertex),
interpolated perspective-correctly (`smooth`). Phong = world position and unnormalized normal
interpolated perspective-correctly, renormalized per fragment.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np  # noqa: E402
import pyrender  # noqa: E402
from pyrender.renderer import Renderer  # noqa: E402
from OpenGL import GL  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from xr_scene import SceneError, load_scene  # noqa: E402
from exr_io import write_exr, write_manifest  # noqa: E402

SHADER_SRC = Path(__file__).resolve().parent / "shaders"
MAX_LIGHTS = 8
MODES = {"flat": 0, "gouraud": 1, "phong": 2}

# ---------------------------------------------------------------------------------------------
# pyrender patches: float framebuffer with a chosen sample count, float readback, our uniforms
# ---------------------------------------------------------------------------------------------
MSAA_SAMPLES = 0
_SCENE_UNIFORMS: dict = {}


def _configure_main_framebuffer(self):
    if (self._main_fb is not None and
            (self.viewport_width, self.viewport_height) != self._main_fb_dims):
        self._delete_main_framebuffer()
    if self._main_fb is not None:
        return
    w, h = self.viewport_width, self.viewport_height
    self._main_cb, self._main_db = GL.glGenRenderbuffers(2)
    GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, self._main_cb)
    GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_RGBA32F, w, h)
    GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, self._main_db)
    GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_DEPTH_COMPONENT32F, w, h)
    self._main_fb = GL.glGenFramebuffers(1)
    GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, self._main_fb)
    GL.glFramebufferRenderbuffer(GL.GL_DRAW_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0,
                                 GL.GL_RENDERBUFFER, self._main_cb)
    GL.glFramebufferRenderbuffer(GL.GL_DRAW_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT,
                                 GL.GL_RENDERBUFFER, self._main_db)
    # the "multisample" buffer pyrender draws into: MSAA_SAMPLES = 0 makes it single-sample
    self._main_cb_ms, self._main_db_ms = GL.glGenRenderbuffers(2)
    GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, self._main_cb_ms)
    GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, MSAA_SAMPLES, GL.GL_RGBA32F, w, h)
    GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, self._main_db_ms)
    GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, MSAA_SAMPLES,
                                        GL.GL_DEPTH_COMPONENT32F, w, h)
    self._main_fb_ms = GL.glGenFramebuffers(1)
    GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, self._main_fb_ms)
    GL.glFramebufferRenderbuffer(GL.GL_DRAW_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0,
                                 GL.GL_RENDERBUFFER, self._main_cb_ms)
    GL.glFramebufferRenderbuffer(GL.GL_DRAW_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT,
                                 GL.GL_RENDERBUFFER, self._main_db_ms)
    status = GL.glCheckFramebufferStatus(GL.GL_DRAW_FRAMEBUFFER)
    if status != GL.GL_FRAMEBUFFER_COMPLETE:
        raise RuntimeError(f"float framebuffer incomplete: 0x{status:x}")
    self._main_fb_dims = (w, h)


def _read_main_framebuffer(self, scene, flags):
    """Returns (RGBA f32 (H, W, 4), view-space depth f64 (H, W)), row 0 = top."""
    w, h = self._main_fb_dims
    GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self._main_fb_ms)
    GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, self._main_fb)
    # a resolve when MSAA_SAMPLES > 0, a plain copy otherwise
    GL.glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL.GL_COLOR_BUFFER_BIT, GL.GL_NEAREST)
    GL.glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL.GL_DEPTH_BUFFER_BIT, GL.GL_NEAREST)
    GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self._main_fb)
    GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
    zbuf = GL.glReadPixels(0, 0, w, h, GL.GL_DEPTH_COMPONENT, GL.GL_FLOAT)
    z = np.frombuffer(zbuf, dtype=np.float32).reshape(h, w)[::-1].astype(np.float64)
    cbuf = GL.glReadPixels(0, 0, w, h, GL.GL_RGBA, GL.GL_FLOAT)
    color = np.frombuffer(cbuf, dtype=np.float32).reshape(h, w, 4)[::-1].copy()
    cam = scene.main_camera_node.camera
    n, f = cam.znear, cam.zfar
    bg = z >= 1.0
    if isinstance(cam, pyrender.OrthographicCamera):
        depth = n + z * (f - n)
    else:
        zn = 2.0 * z - 1.0
        depth = 2.0 * n * f / (f + n - zn * (f - n))
    depth[bg] = 0.0
    return color, depth


_orig_bind_and_draw = Renderer._bind_and_draw_primitive


def _bind_and_draw_primitive(self, primitive, pose, program, flags):
    for k, v in _SCENE_UNIFORMS.items():
        program.set_uniform(k, v)
    for k, v in getattr(primitive, "_xr_uniforms", {}).items():
        program.set_uniform(k, v)
    return _orig_bind_and_draw(self, primitive, pose, program, flags)


Renderer._configure_main_framebuffer = _configure_main_framebuffer
Renderer._read_main_framebuffer = _read_main_framebuffer
Renderer._bind_and_draw_primitive = _bind_and_draw_primitive


def shader_dir() -> str:
    """Assemble mesh.vert / mesh.frag with lighting.glsl pasted in, in a temporary folder."""
    d = Path(tempfile.mkdtemp(prefix="xr_shaders_"))
    lighting = (SHADER_SRC / "lighting.glsl").read_text()
    for name in ("mesh.vert", "mesh.frag"):
        text = (SHADER_SRC / name).read_text().replace("// #include lighting.glsl", lighting)
        (d / name).write_text(text)
    return str(d)


# ---------------------------------------------------------------------------------------------
# scene conversion
# ---------------------------------------------------------------------------------------------
def scene_uniforms(scene) -> dict:
    if len(scene.lights) > MAX_LIGHTS:
        raise SceneError(f"at most {MAX_LIGHTS} lights")
    u = {"xr_eye": scene.camera.eye, "xr_Ia": scene.ambient, "xr_nlights": len(scene.lights),
         "xr_blinn": int(scene.specular == "blinn"), "xr_clamp": int(scene.clamp),
         "xr_two_sided": int(scene.two_sided),
         "xr_flat_centroid": int(scene.flat_color == "centroid")}
    for i, l in enumerate(scene.lights):
        u[f"xr_lkind[{i}]"] = 0 if l.kind == "point" else 1
        u[f"xr_lint[{i}]"] = l.intensity
        if l.kind == "point":
            u[f"xr_lpos[{i}]"] = l.position
            u[f"xr_lhas_att[{i}]"] = int(l.attenuation is not None)
            u[f"xr_latt[{i}]"] = l.attenuation if l.attenuation is not None else np.array([1.0, 0, 0])
        else:
            u[f"xr_ldir[{i}]"] = -l.direction / np.linalg.norm(l.direction)
            u[f"xr_lhas_att[{i}]"] = 0
    return u


def build_scene(scene, mode: str | None = None, double_sided: bool = True):
    """pyrender.Scene with one node per object (triangle soup, unshared vertices) and camera.
    double_sided=False lets OpenGL cull back faces (bench_pyrender.py --cull only: SPEC draws
    both windings)."""
    global _SCENE_UNIFORMS
    _SCENE_UNIFORMS = scene_uniforms(scene)
    bg = np.concatenate([scene.background, [0.0]])
    ps = pyrender.Scene(bg_color=bg, ambient_light=np.zeros(3))
    for o in scene.objects:
        t = len(o.corners)
        pos = o.corners.reshape(-1, 3)
        nrm = o.normals.reshape(-1, 3)
        face = np.repeat(o.face_normals, 3, axis=0)
        cen = np.repeat(o.corners.mean(axis=1), 3, axis=0)
        mat = pyrender.MetallicRoughnessMaterial(doubleSided=double_sided)
        prim = pyrender.Primitive(
            positions=pos, normals=nrm,
            tangents=np.concatenate([face, np.zeros((3 * t, 1))], 1),
            texcoord_0=cen[:, :2], texcoord_1=np.stack([cen[:, 2], np.zeros(3 * t)], 1),
            material=mat, mode=pyrender.constants.GLTF.TRIANGLES)
        m = o.material
        prim._xr_uniforms = {"xr_Ka": m.Ka, "xr_Kd": m.Kd, "xr_Ks": m.Ks, "xr_n": float(m.n),
                             "xr_mode": MODES[mode or o.shading]}
        ps.add(pyrender.Mesh([prim]))
    cam = scene.camera
    aspect = cam.width / cam.height
    if cam.fov_y_deg is not None:
        pc = pyrender.PerspectiveCamera(yfov=math.radians(cam.fov_y_deg), znear=cam.near,
                                        zfar=cam.far, aspectRatio=aspect)
    else:
        ymag = cam.ortho_height / 2
        pc = pyrender.OrthographicCamera(xmag=ymag * aspect, ymag=ymag, znear=cam.near,
                                         zfar=cam.far)
    ps.add(pc, pose=cam.camera_to_world())
    return ps


def make_renderer(width, height, msaa=0):
    global MSAA_SAMPLES
    MSAA_SAMPLES = msaa
    r = pyrender.OffscreenRenderer(width, height)
    r._renderer._program_cache = pyrender.shader_program.ShaderProgramCache(shader_dir=shader_dir())
    return r


def render(renderer, pscene):
    color, depth = renderer.render(pscene)
    return color, depth


def gl_info():
    return {"GL_RENDERER": GL.glGetString(GL.GL_RENDERER).decode(),
            "GL_VERSION": GL.glGetString(GL.GL_VERSION).decode()}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--mode", choices=list(MODES), help="override every object's shading mode")
    ap.add_argument("--msaa", type=int, default=0, help="samples per pixel of the framebuffer "
                    "(0 = single sample at the pixel centre; pyrender's default is 4)")
    ap.add_argument("--manifest")
    a = ap.parse_args(argv)
    try:
        scene = load_scene(a.scene)
        t0 = time.perf_counter()
        renderer = make_renderer(scene.camera.width, scene.camera.height, a.msaa)
        pscene = build_scene(scene, a.mode)
        color, depth = render(renderer, pscene)
        secs = time.perf_counter() - t0
        info = gl_info()
        renderer.delete()
    except (SceneError, KeyError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = Path(a.output)
    write_exr(out, color)
    depth_path = out.with_name(out.name[:-4] + ".depth.exr") if out.name.endswith(".exr") else out.with_suffix(".depth.exr")
    write_exr(depth_path, depth)
    modes = sorted({a.mode or o.shading for o in scene.objects})
    print(f"{out}: {scene.camera.width}x{scene.camera.height}, mode {','.join(modes)}, "
          f"{secs * 1000:.0f} ms (incl. context + shader compile)", file=sys.stderr)
    if a.manifest:
        write_manifest(a.manifest, {
            "tool": "pyrender", "version": pyrender.__version__,
            "pyopengl_platform": os.environ.get("PYOPENGL_PLATFORM"), **info,
            "scene": str(a.scene), "scene_sha256": scene.sha256,
            "image": out.name, "depth_image": depth_path.name,
            "shading": modes, "flat_color": scene.flat_color, "specular": scene.specular,
            "msaa_samples": a.msaa,
            "coverage": ("one sample per pixel at its centre (MSAA patched to 0)" if a.msaa == 0
                         else f"{a.msaa}x MSAA: edge pixels are averages"),
            "framebuffer": "GL_RGBA32F colour, GL_DEPTH_COMPONENT32F depth, read back as GL_FLOAT",
            "channels": "OUT.exr: R,G,B linear (clamped per SPEC in the shader when clamp = true), "
                        "A = 1 covered / 0 background; OUT.depth.exr: Y = view-space depth, 0 background",
            "shaders": "scripts/shaders/{mesh.vert,mesh.frag,lighting.glsl}",
            "render_seconds": round(secs, 3), "triangles": scene.triangle_count,
        })
    return 0


if __name__ == "__main__":
    sys.exit(main())
