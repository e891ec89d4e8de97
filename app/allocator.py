"""Process memory tuning for large numpy work (the `seam` command and benchmarks call it).

glibc returns every freed block above 128 KiB to the kernel and maps fresh, zeroed pages
for the next one; on small virtual machines that page faulting can cost more than the
arithmetic of loading a large BVH or running FK on it, and makes their times erratic.
Keeping freed memory for reuse avoids it. Only the allocator's thresholds change; nothing
else about the process does."""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_done = False


def reuse_freed_memory(mmap_threshold: int = 1 << 30, trim_threshold: int = 2 << 30) -> bool:
    """Keep freed blocks up to `mmap_threshold` bytes in the heap for reuse. Returns whether
    the allocator accepted it (glibc only; elsewhere nothing happens)."""
    global _done
    if _done or not sys.platform.startswith("linux"):
        return _done
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        ok = bool(libc.mallopt(_M_MMAP_THRESHOLD, mmap_threshold)) and bool(
            libc.mallopt(_M_TRIM_THRESHOLD, trim_threshold)
        )
    except (OSError, AttributeError):
        ok = False
    _done = ok
    return ok
