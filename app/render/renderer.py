"""moderngl renderer: draws the scene into an offscreen framebuffer (colour + depth) that
the viewport panel shows as an imgui image. GL objects live here and nowhere else."""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from importlib import resources
from typing import Any, cast

import moderngl
import numpy as np

from .camera import Camera
from .picture import Picture

SHADERS = resources.files("app.render") / "shaders"  # package data: found installed too
BACKGROUND = (0.115, 0.125, 0.145, 1.0)
ROW = 11  # an instance row: a (3), b (3), radius, colour (3), lift; a joint has a == b


@dataclass
class Figure:
    """What to draw of one actor this frame (world metres)."""

    positions: np.ndarray  # (J, 3)
    bones: np.ndarray  # (K, 2) joint index pairs
    color: tuple[float, float, float]
    joint_radius: float
    bone_radius: float
    joint_colors: np.ndarray | None = None  # (J, 3) per-joint colours (overlays), else `color`
    lift: float = 0.0  # depth drawn this much nearer the eye (m): shows over a figure it coincides with


def _read_shader(name: str) -> str:
    return (SHADERS / name).read_text()


def _uniform(prog: moderngl.Program, name: str) -> moderngl.Uniform:
    # the stubs type prog[name] as any program member (uniform, block, attribute,
    # varying); these names are plain uniforms of our shaders
    return cast(moderngl.Uniform, prog[name])


class Renderer:
    def __init__(self, ctx: moderngl.Context | None = None):
        self.ctx = ctx or moderngl.create_context()
        self.gl_seconds = 0.0  # time spent in GL calls, for the frame-time bench
        self.bone_prog = self.ctx.program(
            vertex_shader=_read_shader("bones.vert"), fragment_shader=_read_shader("bones.frag")
        )
        self.line_prog = self.ctx.program(
            vertex_shader=_read_shader("lines.vert"), fragment_shader=_read_shader("lines.frag")
        )
        self.sprite_prog = self.ctx.program(
            vertex_shader=_read_shader("sprites.vert"), fragment_shader=_read_shader("sprites.frag")
        )
        self._sprites = self.ctx.buffer(reserve=8 * 4 * 256, dynamic=True)
        self._sprites_cap = 256
        self._sprite_vao = self.ctx.vertex_array(
            self.sprite_prog, [(self._sprites, "3f 1f 3f 1f", "in_center", "in_radius", "in_color", "in_lift")]
        )
        corners = np.array([(0, -1), (1, -1), (0, 1), (1, 1)], "f4")
        self._corners = self.ctx.buffer(corners.tobytes())
        self._bones = self.ctx.buffer(reserve=ROW * 4 * 256, dynamic=True)
        self._bones_cap = 256
        self._bone_vao = self.ctx.vertex_array(
            self.bone_prog,
            [
                (self._corners, "2f", "in_corner"),
                (self._bones, "3f 3f 1f 3f 1f/i", "i_a", "i_b", "i_radius", "i_color", "i_lift"),
            ],
        )
        self._overlay = self.ctx.buffer(reserve=7 * 4 * 1024, dynamic=True)
        self._overlay_cap = 1024
        self._overlay_vao = self.ctx.vertex_array(self.line_prog, [(self._overlay, "3f 4f", "in_position", "in_color")])
        self._grid: tuple[moderngl.VertexArray, moderngl.Buffer] | None = None
        self._grid_key: tuple[float, float, float] | None = None
        self.fbo: moderngl.Framebuffer | None = None  # made by ensure_size()
        self.texture: moderngl.Texture | None = None
        self.size = (0, 0)
        self._pictures: dict[str, Picture] = {}
        self._drawn: bytes | None = None  # what the framebuffer holds (render()'s inputs, hashed)

    def release(self) -> None:
        """Free the GL objects made here, while their context is current (the editor's last
        frame): none is left for a later garbage collection to free without one."""
        owned: list[Any] = [self.bone_prog, self.line_prog, self.sprite_prog, self._sprites, self._sprite_vao]
        owned += [self._corners, self._bones, self._bone_vao, self._overlay, self._overlay_vao]
        owned += list(self._grid or ()) + [self.fbo, self.texture, getattr(self, "_depth", None)]
        owned += [p.texture for p in self._pictures.values()]
        for obj in owned:
            if obj is not None:
                obj.release()
        self._grid, self.fbo, self.texture, self._drawn = None, None, None, None
        self._pictures.clear()

    def picture(self, name: str) -> Picture:
        """The picture called `name` (a panel's image), made on first use."""
        if name not in self._pictures:
            self._pictures[name] = Picture(self.ctx)
        return self._pictures[name]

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
        self._drawn = None

    def _target(self) -> tuple[moderngl.Framebuffer, moderngl.Texture]:
        """The framebuffer and its colour texture (the viewport calls ensure_size() first)."""
        assert self.fbo is not None and self.texture is not None, "ensure_size() before drawing"
        return self.fbo, self.texture

    def _grid_vao(self, floor_size: float, center: np.ndarray) -> tuple[moderngl.VertexArray, moderngl.Buffer]:
        """The floor grid, `floor_size` across, around `center` (x, z) in whole metres: the
        lines stay where they are in the world while the grid goes where the camera looks."""
        cx, cz = (float(np.round(v)) for v in center)
        key = (round(floor_size, 3), cx, cz)
        if self._grid_key == key and self._grid is not None:  # the key is set with the grid
            return self._grid
        if self._grid is not None:
            for obj in self._grid:
                obj.release()
        half = floor_size / 2
        step = 0.5 if floor_size <= 20 else 1.0
        ticks = np.arange(-half, half + 1e-9, step)
        lines = []
        for t in ticks:
            major = abs(t - round(t)) < 1e-9
            c = (0.42, 0.44, 0.48, 0.9) if major else (0.30, 0.32, 0.35, 0.7)
            # the world's axes in colour, where the grid reaches them: X red, Z blue
            cx_col = (0.75, 0.30, 0.30, 1.0) if abs(cz + t) < 1e-9 else c
            cz_col = (0.30, 0.45, 0.80, 1.0) if abs(cx + t) < 1e-9 else c
            x0, x1, z0, z1 = cx - half, cx + half, cz - half, cz + half
            lines += [(x0, 0, cz + t, *cx_col), (x1, 0, cz + t, *cx_col)]
            lines += [(cx + t, 0, z0, *cz_col), (cx + t, 0, z1, *cz_col)]
        lbuf = self.ctx.buffer(np.array(lines, "f4").tobytes())
        lvao = self.ctx.vertex_array(self.line_prog, [(lbuf, "3f 4f", "in_position", "in_color")])
        self._grid = (lvao, lbuf)
        self._grid_key = key
        return self._grid

    # --- drawing -------------------------------------------------------------------------

    @staticmethod
    def _fill(buf: moderngl.Buffer, cap: int, data: np.ndarray, cols: list[int], width: int) -> int:
        """Write rows of `data` (those columns) into a dynamic buffer; returns its capacity."""
        if len(data) > cap:
            cap = 1 << int(np.ceil(np.log2(len(data))))
            buf.orphan(cap * width * 4)
        buf.write(np.ascontiguousarray(data[:, cols], dtype="f4").tobytes())
        return cap

    def _set_camera(self, prog: moderngl.Program, camera: Camera) -> np.ndarray:
        w, h = self.size
        proj = camera.projection(w / h)
        _uniform(prog, "u_view").write(camera.view().T.astype("f4").tobytes())
        _uniform(prog, "u_projection").write(proj.T.astype("f4").tobytes())
        _uniform(prog, "u_depth").value = (float(proj[2, 2]), float(proj[2, 3]))
        return proj

    def _draw_bones(self, camera: Camera, bones: np.ndarray) -> None:
        if not len(bones):
            return
        self._bones_cap = self._fill(self._bones, self._bones_cap, bones, list(range(ROW)), ROW)
        self._set_camera(self.bone_prog, camera)
        self._bone_vao.render(moderngl.TRIANGLE_STRIP, vertices=4, instances=len(bones))

    def _draw_sprites(self, camera: Camera, spheres: np.ndarray, height: int) -> None:
        if not len(spheres):
            return
        self._sprites_cap = self._fill(self._sprites, self._sprites_cap, spheres, [0, 1, 2, 6, 7, 8, 9, 10], 8)
        self._set_camera(self.sprite_prog, camera)
        _uniform(self.sprite_prog, "u_pixels_per_unit").value = height / (2 * np.tan(np.radians(camera.fov) / 2))
        self._sprite_vao.render(moderngl.POINTS, vertices=len(spheres))

    @staticmethod
    def instances(figures: list[Figure]):
        """Instance rows (a, b, radius, colour, lift) for the joints and for the bones."""
        joints, bones = [], []
        for fig in figures:
            p = fig.positions
            ok = np.isfinite(p).all(axis=1)
            col = (
                np.broadcast_to(np.asarray(fig.color, float), p.shape) if fig.joint_colors is None else fig.joint_colors
            )
            s = np.empty((int(ok.sum()), ROW))
            s[:, 0:3] = p[ok]
            s[:, 3:6] = p[ok]
            s[:, 6] = fig.joint_radius
            s[:, 7:10] = np.minimum(np.asarray(col)[ok] * 1.15 + 0.05, 1.0)
            s[:, 10] = fig.lift
            joints.append(s)
            if len(fig.bones) and fig.bone_radius > 0:
                b = fig.bones[ok[fig.bones[:, 0]] & ok[fig.bones[:, 1]]]
                c = np.empty((len(b), ROW))
                c[:, 0:3] = p[b[:, 0]]
                c[:, 3:6] = p[b[:, 1]]
                c[:, 6] = fig.bone_radius
                c[:, 7:10] = np.asarray(fig.color) * 0.85
                c[:, 10] = fig.lift
                bones.append(c)
        cat = lambda xs: np.concatenate(xs) if xs else np.zeros((0, ROW))
        return cat(joints), cat(bones)

    def render(
        self,
        camera: Camera,
        figures: list[Figure],
        floor_size: float,
        overlay: np.ndarray | None = None,
        floor: bool = True,
    ) -> int:
        """Draw into the framebuffer; returns the texture's GL name for imgui.image.
        `overlay`: line segments (2n, 7) of position and colour (contacts, slide trails);
        `floor`: draw the grid (around the camera's target)."""
        joints, bones = self.instances(figures)
        t0 = time.perf_counter()
        w, h = self.size
        vp = camera.view_projection(w / h).T.astype("f4").tobytes()  # column-major for GL
        fbo, texture = self._target()
        # a frame like the last one (paused, nothing moved) is the picture already drawn: in
        # software GL the draw is most of an idle editor's frame
        key = hashlib.blake2b(
            b"".join(
                (
                    vp,
                    joints.tobytes(),
                    bones.tobytes(),
                    b"" if overlay is None else np.ascontiguousarray(overlay).tobytes(),
                    np.array([w, h, floor, floor_size, *camera.target], float).tobytes(),
                )
            ),
            digest_size=16,
        ).digest()
        if key == self._drawn:
            return texture.glo
        self._drawn = key
        fbo.use()
        self.ctx.viewport = (0, 0, w, h)
        fbo.clear(*BACKGROUND, depth=1.0)
        self.ctx.enable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.PROGRAM_POINT_SIZE)
        _uniform(self.line_prog, "u_view_projection").write(vp)
        if floor:  # no filled ground: in software a full-frame fill costs like the figures
            self._grid_vao(floor_size, camera.target[[0, 2]])[0].render(moderngl.LINES)
        self._draw_bones(camera, bones)
        self._draw_sprites(camera, joints, h)
        if overlay is not None and len(overlay):
            self._overlay_cap = self._fill(self._overlay, self._overlay_cap, overlay, list(range(7)), 7)
            self._overlay_vao.render(moderngl.LINES, vertices=len(overlay))
        self.ctx.disable(moderngl.DEPTH_TEST)
        self.ctx.screen.use()
        self.gl_seconds += time.perf_counter() - t0
        return texture.glo

    def read_pixels(self) -> np.ndarray:
        """The framebuffer as (H, W, 4) uint8, top row first (for tests)."""
        w, h = self.size
        fbo, _ = self._target()
        data = np.frombuffer(fbo.read(components=4), dtype=np.uint8).reshape(h, w, 4)
        return data[::-1].copy()
