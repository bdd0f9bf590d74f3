"""Atomic file writing and JSON conversion (private).

Files are written to a temporary file in the destination folder and
renamed into place, so a crash never leaves a half-written result. The
temporary files are named ``.ecd-opt-tmp-<name>.<random><suffix>``
(:data:`TMP_PREFIX`): one that a killed run left behind is recognised as
the package's own and removed by the next run into that folder
(:mod:`ecd_opt._rundir`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

#: name prefix of the temporary files of :func:`atomic_path`
TMP_PREFIX = ".ecd-opt-tmp-"


def to_jsonable(obj: Any) -> Any:
    """Convert numpy arrays/scalars, enums, dataclasses, paths to JSON types.

    Non-finite floats become ``None`` (JSON has no NaN/inf); a complex
    number becomes ``[re, im]`` (a complex array whose imaginary parts all
    vanish becomes its real part).
    """
    if isinstance(obj, enum.Enum):
        return obj.value
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        if hasattr(obj, "to_dict"):
            return to_jsonable(obj.to_dict())
        return to_jsonable(dataclasses.asdict(obj))
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        if np.iscomplexobj(obj):
            scale = max(1.0, float(np.max(np.abs(obj)))) if obj.size else 1.0
            if np.all(np.abs(obj.imag) <= 1e-12 * scale):
                return to_jsonable(obj.real.tolist())
        return to_jsonable(obj.tolist())
    if isinstance(obj, (complex, np.complexfloating)):
        return [to_jsonable(obj.real), to_jsonable(obj.imag)]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dumps(obj: Any) -> str:
    """JSON text of ``obj`` after :func:`to_jsonable`."""
    return json.dumps(to_jsonable(obj), indent=2, allow_nan=False)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it into place.

    For writers that need a file name rather than a file object (matplotlib's
    animation writers). On any exception the temporary file is removed and
    ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f"{TMP_PREFIX}{path.name[:64]}.", suffix=suffix,
                               dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; results are ordinary files
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write(path: str | os.PathLike[str], writer: Callable[[IO[bytes]], None]) -> Path:
    """Write a file atomically: ``writer`` fills a temp file that is then renamed."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        writer(fh)
        fh.flush()
        os.fsync(fh.fileno())
    return Path(path)


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) atomically."""
    def _w(fh: IO[bytes]) -> None:
        fh.write(text.encode("utf-8"))

    return atomic_write(path, _w)


def write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as JSON atomically."""
    return write_text(path, dumps(obj) + "\n")


def write_npz(path: str | os.PathLike[str], **arrays: Any) -> Path:
    """Write a compressed ``.npz`` atomically."""
    return atomic_write(path, lambda fh: np.savez_compressed(fh, **arrays))


def save_figure(fig: Any, path: str | os.PathLike[str], **kwargs: Any) -> Path:
    """Save a matplotlib figure atomically (format from the suffix)."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    return atomic_write(path, lambda fh: fig.savefig(fh, format=fmt, **kwargs))
