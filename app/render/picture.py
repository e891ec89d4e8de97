"""A picture the GUI draws (the Match view's heat map): an RGBA image as a GL texture,
uploaded again only when what it shows changes."""

from __future__ import annotations

import moderngl
import numpy as np


class Picture:
    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.texture: moderngl.Texture | None = None
        self.key: object = None

    def show(self, key: object, make) -> int:
        """The texture's GL name for imgui; `make()` gives the (H, W, 4) uint8 image, top row
        first, when `key` differs from the last one shown."""
        if self.texture is None or key != self.key:
            rgba = np.ascontiguousarray(make(), dtype=np.uint8)
            h, w = rgba.shape[:2]
            if self.texture is None or self.texture.size != (w, h):
                if self.texture is not None:
                    self.texture.release()
                self.texture = self.ctx.texture((w, h), 4)
                self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)  # one cell, one colour
            self.texture.write(rgba.tobytes())
            self.key = key
        return self.texture.glo
