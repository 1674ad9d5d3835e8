"""Refuse a sampling that would not fit in memory before allocating it, saying how big it would be."""

import math
import os

from trackcore.errors import ParameterError

_FALLBACK = 8 << 30  # when the system does not say how much memory it has
TRACK_BYTES = 64  # per track and frame: samples, slopes and the copies made on the way to a file
NODE_BYTES = 384  # per node and frame: forward kinematics' 4x4 matrices and their temporaries


def available_bytes():
    """Memory this process may reasonably use: half of what the system reports available."""
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") // 2
    except (ValueError, OSError, AttributeError):
        return _FALLBACK


def check_fits(frames, bytes_per_frame, what):
    """Raise ParameterError when ``frames`` x ``bytes_per_frame`` exceeds the memory available."""
    need = frames * bytes_per_frame
    limit = available_bytes()
    if need > limit:
        counted = f"{frames:,}" if frames < 10 ** 15 else f"{float(frames):.3g}"
        raise ParameterError(f"{what}: {counted} frames would take about {_size(need)} of memory, "
                             f"more than the {_size(limit)} available")


def _size(count):
    exponent = min(int(math.log(max(count, 1), 1024)), 5)
    scaled = count / 1024 ** exponent
    return f"{scaled:.1f} {('bytes', 'KiB', 'MiB', 'GiB', 'TiB', 'PiB')[exponent]}" if scaled < 1e4 else \
        f"{scaled:.3g} PiB"
