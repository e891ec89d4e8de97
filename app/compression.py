"""Compression preview: encode a bin clip in a worker thread; each result becomes a bin
item of its own (so results can be compared) that actor B shows when asked, over or
beside the original on A, its joints coloured by their error.

Plain state and a thread; no GL, no imgui. The numbers shown are those of
core.codec.metrics, the same the benchmark prints."""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import numpy as np

from core import codec
from core.clip import Clip
from core.codec import container, metrics


@dataclass
class PreviewResult:
    source: Clip
    decoded: Clip
    error: metrics.Error
    size: metrics.Size
    codec: str
    bound_cm: float | None
    encode_s: float
    plants: list  # where the original's feet were planted (kept in the .seamz file)
    data: bytes = b""  # the .seamz file's bytes (Save .seamz writes them)

    def joint_errors(self, frame: int) -> np.ndarray:
        """Per-joint error (cm) of the decoded clip at `frame`."""
        e = self.error.per_joint_frame
        return e[min(max(frame, 0), len(e) - 1)]

    @property
    def legend_scale(self) -> float:
        """The error (cm) shown red: the bound, else the measured maximum."""
        return self.bound_cm or max(self.error.max, 1e-6)


class CompressionPreview:
    def __init__(self):
        self.codec = "seam"
        self.bound_cm = 0.01
        self.shell_cm = metrics.DEFAULT_SHELL_CM
        self.overlay = True
        self.item = None  # the bin item being (or last) compressed
        self.progress = 0.0
        self.running = False
        self.message = ""
        self.current = None  # the result's bin item whose figures the panel shows
        self.auto_show = True  # a new result goes on B: the first time, and while B shows one
        self._finished: PreviewResult | None = None  # the worker's result, taken once
        self._failed: str | None = None
        self._thread: threading.Thread | None = None

    @property
    def result(self) -> PreviewResult | None:
        """The result the panel shows (None when its bin item is gone)."""
        return self.current.preview if self.current is not None else None

    def take(self) -> tuple[PreviewResult | None, str | None]:
        """The finished job's result, or its failure, once."""
        if self.running:
            return None, None
        r, f = self._finished, self._failed
        self._finished = self._failed = None
        return r, f

    def start(self, item) -> bool:
        """Encode `item`'s clip in a worker thread; False if a job is already running."""
        if self.running or item is None or not isinstance(item.motion, Clip):
            return False
        self.item, self.progress, self.running, self.message = item, 0.0, True, "encoding..."
        clip, name, bound, shell = item.motion, self.codec, self.bound_cm, self.shell_cm

        def work():
            try:
                t = time.perf_counter()
                data = codec.compress(clip, name, bound, shell, progress=self._set_progress)
                encode_s = time.perf_counter() - t
                packed = container.loads(data)
                decoded = packed.clip()
                decoded.name = f"{clip.name} [{name}{f' {bound:g} cm' if name == 'seam' else ''}]"
                err = metrics.error(clip, decoded, shell)
                self._finished = PreviewResult(
                    clip,
                    decoded,
                    err,
                    metrics.size(clip, len(data)),
                    name,
                    bound if name == "seam" else None,
                    encode_s,
                    packed.plants,
                    data,
                )
                self.message = f"{len(data)} bytes in {encode_s:.1f} s"
            except Exception as e:  # the editor shows it; it never takes the editor down
                self.message = f"compression failed: {type(e).__name__}: {e}"
                self._failed = f"Compressing {clip.name} failed: {type(e).__name__}: {e}"
            finally:
                self.progress = 1.0
                self.running = False

        self._thread = threading.Thread(target=work, name="seam-compress", daemon=True)
        self._thread.start()
        return True

    def _set_progress(self, f: float) -> None:
        self.progress = float(f)

    def wait(self, timeout: float | None = None) -> None:
        if self._thread is not None:
            self._thread.join(timeout)


def error_colors(errors: np.ndarray, scale_cm: float) -> np.ndarray:
    """(J, 3) colours: green at no error, yellow at half the scale, red at the scale and beyond."""
    t = np.clip(np.asarray(errors) / max(scale_cm, 1e-12), 0.0, 1.0)
    r = np.clip(2 * t, 0, 1)
    g = np.clip(2 * (1 - t), 0, 1)
    return np.stack([0.15 + 0.85 * r, 0.2 + 0.75 * g, 0.15 * np.ones_like(t)], axis=-1)
