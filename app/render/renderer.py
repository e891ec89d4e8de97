"""moderngl renderer: draws the scene into an offscreen framebuffer (colour + depth) that
the viewport panel shows as an imgui image. GL objects live here and nowhere else."""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import moderngl
import numpy as np

from .camera import Camera

SHADERS = Path(__file__).resolve().parents[2] / "shaders"
BACKGROUND = (0.115, 0.125, 0.145, 1.0)


@dataclass
class Figure:
    """What to draw of one actor this frame (world metres)."""
    positions: np.ndarray          # (J, 3)
    bones: np.ndarray              # (K, 2) joint index pairs
    color: tuple
    joint_radius: float
    bone_radius: float
    joint_colors: np.ndarray | None = None  # (J, 3) per-joint colours (overlays), else `color`


def _icosphere(subdivisions: int = 2):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(subdivisions):
        cache, faces = {}, []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]
        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            faces += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = faces
    p = np.array(verts, dtype="f4")
    return np.c_[p, p].astype("f4"), np.array(f, dtype="i4")


def _cylinder(sides: int = 14):
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.c_[np.cos(a), np.sin(a)]
    verts = []
    for z in (0.0, 1.0):
        for x, y in ring:
            verts.append((x, y, z, x, y, 0.0))
    idx = []
    for i in range(sides):
        j = (i + 1) % sides
        idx += [(i, j, sides + i), (j, sides + j, sides + i)]
    return np.array(verts, dtype="f4"), np.array(idx, dtype="i4")


def _read_shader(name: str) -> str:
    return (SHADERS / name).read_text()


class Renderer:
    def __init__(self, ctx: moderngl.Context | None = None):
        self.ctx = ctx or moderngl.create_context()
        self.gl_seconds = 0.0  # time spent in GL calls, for the frame-time bench
        self.prog = self.ctx.program(vertex_shader=_read_shader("instanced.vert"),
                                     fragment_shader=_read_shader("instanced.frag"))
        self.line_prog = self.ctx.program(vertex_shader=_read_shader("lines.vert"),
                                          fragment_shader=_read_shader("lines.frag"))
        self._meshes = {}
        for kind, (verts, idx) in (("sphere", _icosphere(2)), ("cylinder", _cylinder())):
            vbo = self.ctx.buffer(verts.tobytes())
            ibo = self.ctx.buffer(idx.tobytes())
            inst = self.ctx.buffer(reserve=10 * 4 * 256, dynamic=True)
            vao = self.ctx.vertex_array(self.prog, [
                (vbo, "3f 3f", "in_position", "in_normal"),
                (inst, "3f 3f 1f 3f/i", "i_a", "i_b", "i_radius", "i_color"),
            ], index_buffer=ibo)
            self._meshes[kind] = [vao, inst, 256]
        self._grid = None
        self._grid_key = None
        self.fbo = None
        self.texture = None
        self.size = (0, 0)

    # --- targets -------------------------------------------------------------------------

    def ensure_size(self, width: int, height: int) -> None:
        width, height = max(int(width), 8), max(int(height), 8)
        if (width, height) == self.size:
            return
        for obj in (self.fbo, self.texture, getattr(self, "_depth", None)):
            if obj is not None:
                obj.release()
        self.texture = self.ctx.texture((width, height), 4)
        self.texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self._depth = self.ctx.depth_renderbuffer((width, height))
        self.fbo = self.ctx.framebuffer([self.texture], self._depth)
        self.size = (width, height)

    def _grid_vao(self, floor_size: float):
        key = round(floor_size, 3)
        if self._grid_key == key:
            return self._grid
        if self._grid is not None:
            for obj in self._grid[1:]:
                obj.release()
        half = floor_size / 2
        step = 0.5 if floor_size <= 20 else 1.0
        ticks = np.arange(-half, half + 1e-9, step)
        lines = []
        for t in ticks:
            major = abs(t - round(t)) < 1e-9
            c = (0.42, 0.44, 0.48, 0.9) if major else (0.30, 0.32, 0.35, 0.7)
            cx = (0.75, 0.30, 0.30, 1.0) if abs(t) < 1e-9 else c
            cz = (0.30, 0.45, 0.80, 1.0) if abs(t) < 1e-9 else c
            lines += [(-half, 0, t, *cx), (half, 0, t, *cx), (t, 0, -half, *cz), (t, 0, half, *cz)]
        ground = [(-half, -0.002, -half), (half, -0.002, -half), (half, -0.002, half),
                  (-half, -0.002, -half), (half, -0.002, half), (-half, -0.002, half)]
        ground = [(*p, 0.17, 0.18, 0.20, 1.0) for p in ground]
        lbuf = self.ctx.buffer(np.array(lines, "f4").tobytes())
        gbuf = self.ctx.buffer(np.array(ground, "f4").tobytes())
        lvao = self.ctx.vertex_array(self.line_prog, [(lbuf, "3f 4f", "in_position", "in_color")])
        gvao = self.ctx.vertex_array(self.line_prog, [(gbuf, "3f 4f", "in_position", "in_color")])
        self._grid = ((lvao, gvao), lbuf, gbuf, lvao, gvao)
        self._grid_key = key
        return self._grid

    # --- drawing -------------------------------------------------------------------------

    def _draw_instances(self, kind: str, data: np.ndarray) -> None:
        if not len(data):
            return
        vao, inst, cap = self._meshes[kind]
        if len(data) > cap:
            cap = 1 << int(np.ceil(np.log2(len(data))))
            inst.orphan(cap * 10 * 4)
            self._meshes[kind][2] = cap
        inst.write(data.astype("f4").tobytes())
        self.prog["u_cylinder"].value = 1 if kind == "cylinder" else 0
        vao.render(moderngl.TRIANGLES, instances=len(data))

    @staticmethod
    def instances(figures: list[Figure]):
        """Instance rows (a, b, radius, colour) for the joints and for the bones."""
        spheres, cylinders = [], []
        for fig in figures:
            p = fig.positions
            ok = np.isfinite(p).all(axis=1)
            col = np.broadcast_to(np.asarray(fig.color, float), p.shape) if fig.joint_colors is None \
                else fig.joint_colors
            s = np.empty((int(ok.sum()), 10))
            s[:, 0:3] = p[ok]
            s[:, 3:6] = p[ok]
            s[:, 6] = fig.joint_radius
            s[:, 7:10] = np.minimum(np.asarray(col)[ok] * 1.15 + 0.05, 1.0)
            spheres.append(s)
            if len(fig.bones) and fig.bone_radius > 0:
                b = fig.bones[ok[fig.bones[:, 0]] & ok[fig.bones[:, 1]]]
                c = np.empty((len(b), 10))
                c[:, 0:3] = p[b[:, 0]]
                c[:, 3:6] = p[b[:, 1]]
                c[:, 6] = fig.bone_radius
                c[:, 7:10] = np.asarray(fig.color) * 0.85
                cylinders.append(c)
        cat = lambda xs: np.concatenate(xs) if xs else np.zeros((0, 10))
        return cat(spheres), cat(cylinders)

    def render(self, camera: Camera, figures: list[Figure], floor_size: float) -> int:
        """Draw into the framebuffer; returns the texture's GL name for imgui.image."""
        spheres, cylinders = self.instances(figures)
        t0 = time.perf_counter()
        w, h = self.size
        vp = camera.view_projection(w / h).T.astype("f4").tobytes()  # column-major for GL
        self.fbo.use()
        self.ctx.viewport = (0, 0, w, h)
        self.fbo.clear(*BACKGROUND, depth=1.0)
        self.ctx.enable(moderngl.DEPTH_TEST | moderngl.BLEND)
        self.line_prog["u_view_projection"].write(vp)
        grid = self._grid_vao(floor_size)
        lvao, gvao = grid[0]
        gvao.render(moderngl.TRIANGLES)
        lvao.render(moderngl.LINES)
        self.prog["u_view_projection"].write(vp)
        self.prog["u_eye"].value = tuple(float(v) for v in camera.eye())
        self._draw_instances("cylinder", cylinders)
        self._draw_instances("sphere", spheres)
        self.ctx.disable(moderngl.DEPTH_TEST)
        self.ctx.screen.use()
        self.gl_seconds += time.perf_counter() - t0
        return self.texture.glo

    def read_pixels(self) -> np.ndarray:
        """The framebuffer as (H, W, 4) uint8, top row first (for tests)."""
        w, h = self.size
        data = np.frombuffer(self.fbo.read(components=4), dtype=np.uint8).reshape(h, w, 4)
        return data[::-1].copy()
