"""Output destinations: checked before any work, written as one unit (private).

Notation
--------
``D`` the output folder of a run (``--out D``); its *parent* the folder
that holds it. A run writes into a fresh *staging* folder
``parent/.ecd-opt-stage-<random>`` and, when every file is written, the stage
replaces ``D`` in one rename: ``D`` holds either the previous run or the
new one, never a mix, and never a half-written run. The file
``.ecd-opt-run.json`` (the manifest, written last into the stage) lists the
run's files with their SHA-256; a folder without it is not a complete run.

An exclusive lock on ``parent/.ecd-opt-<hash of D>.lock`` (``flock``) is
held from before the work until the swap, so a second concurrent run into
``D`` fails at once with :class:`~ecd_opt.errors.InputError`.

:func:`check_figure_path` checks a single figure file (``--plot FILE``): a
known format and a writable folder, before the work.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import shutil
import tempfile
import time
import uuid
from collections.abc import Iterable, Iterator
from pathlib import Path

from . import _interrupt
from .errors import InputError

__all__ = ["MANIFEST", "run_folder", "lock_folder", "check_out_dir", "check_figure_path",
           "FIGURE_FORMATS"]

MANIFEST = ".ecd-opt-run.json"
_STAGE_PREFIX = ".ecd-opt-stage-"
_OLD_PREFIX = ".ecd-opt-old-"
#: figure formats of matplotlib's Agg/vector backends (``savefig`` by suffix)
FIGURE_FORMATS: tuple[str, ...] = ("eps", "jpeg", "jpg", "pdf", "pgf", "png", "ps", "raw",
                                   "rgba", "svg", "svgz", "tif", "tiff", "webp")


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def _existing_ancestor(path: Path, option: str) -> tuple[Path, list[Path]]:
    """First existing ancestor of ``path`` and the missing folders below it (top first)."""
    missing: list[Path] = []
    p = path
    while not p.exists():
        if p.is_symlink():
            raise InputError(f"{option} {str(path)!r}: {str(p)!r} is a dangling link")
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    if not p.is_dir():
        raise InputError(f"{option} {str(path)!r}: {str(p)!r} is a file, not a folder")
    return p, missing[::-1]


def _probe(folder: Path, option: str, path: Path) -> None:
    """Raise unless a file can be created (and removed) in ``folder``."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".ecd-opt-probe-", dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise InputError(f"{option} {str(path)!r}: cannot write in {str(folder)!r} "
                         f"({exc.strerror or exc})") from None


def _check_names(path: Path, below: Path, option: str) -> None:
    limit = _name_max(below)
    for part in path.parts:
        if len(os.fsencode(part)) > limit:
            raise InputError(f"{option}: the name {part[:40]!r}... is {len(part)} characters "
                             f"long, more than this file system allows ({limit})")


def _resolve(path: str | os.PathLike[str], option: str) -> Path:
    text = os.fspath(path)
    if not str(text).strip():
        raise InputError(f"{option} must name a folder, got {text!r}")
    return Path(os.path.abspath(text))


def check_out_dir(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """Check that the output folder ``path`` can be created and written; return it absolute.

    Nothing is created. Raises :class:`InputError` naming ``option`` for an
    empty name, a path through a file, an existing file, a name too long,
    or a folder that cannot be written.
    """
    out = _resolve(path, option)
    _check_names(out, Path(out.anchor), option)
    if out.exists() and not out.is_dir():
        raise InputError(f"{option} {str(path)!r} exists and is not a folder")
    cwd = Path(os.path.abspath(os.getcwd()))
    if cwd == out or out in cwd.parents:
        raise InputError(f"{option} {str(path)!r} is the current folder or holds it; the run "
                         "replaces its output folder as a whole, so name a folder inside it")
    anc, _missing = _existing_ancestor(out.parent, option)
    _check_names(out, anc, option)
    _probe(anc, option, out)
    return out


def check_figure_path(path: str | os.PathLike[str], option: str = "--plot") -> Path:
    """Check a figure destination before the work: a known format, a writable folder."""
    out = _resolve(path, option)
    _check_names(out, Path(out.anchor), option)
    fmt = out.suffix.lstrip(".").lower() or "png"
    if fmt not in FIGURE_FORMATS:
        raise InputError(f"{option} {str(path)!r}: unknown figure format {fmt!r}; use one of "
                         f"{', '.join(FIGURE_FORMATS)}")
    if out.is_dir():
        raise InputError(f"{option} {str(path)!r} is a folder, not a file")
    anc, _missing = _existing_ancestor(out.parent, option)
    _check_names(out, anc, option)
    _probe(anc, option, out)
    return out


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _is_replaceable(folder: Path, known: Iterable[str]) -> bool:
    """An empty folder, a folder of an earlier run (manifest) or of only known output names."""
    try:
        names = {p.name for p in folder.iterdir()}
    except OSError:
        return False
    return not names or MANIFEST in names or names <= set(known)


@contextlib.contextmanager
def _lock(out: Path, option: str) -> Iterator[None]:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock, the stage still keeps runs whole
        yield
        return
    key = hashlib.sha256(os.fsencode(out)).hexdigest()[:16]
    lock_path = out.parent / f".ecd-opt-{key}.lock"
    while True:
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise InputError(f"{option} {str(out)!r} is in use by another ecd-opt run "
                                 "(try again when it has finished, or choose another folder)"
                                 ) from None
            raise
        try:  # the holder before us may have removed the file it locked: lock the new one
            same = os.fstat(fd).st_ino == os.stat(lock_path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock_path)
        os.close(fd)


@contextlib.contextmanager
def run_folder(path: str | os.PathLike[str], *, option: str = "--out",
               known: Iterable[str] = (), command: str = "") -> Iterator[Path]:
    """Lock ``path`` and yield a fresh staging folder; on success it replaces ``path``.

    Call it before the work: the lock is taken at once (a concurrent run
    into the same folder raises :class:`InputError`), and the staging folder
    is created beside ``path``. The caller writes every file of the run into
    the yielded folder. On normal exit the manifest is written and the stage
    is renamed to ``path``; an earlier run there is removed. On any
    exception (including ``KeyboardInterrupt``) the stage and any parent
    folders created for it are removed and ``path`` is left as it was.

    Parameters
    ----------
    path : path-like
        The output folder ``D``.
    option : str
        Option name used in error messages.
    known : iterable of str
        File names a run of this command writes: an existing folder holding
        only such names (or a manifest) is an earlier run and is replaced; a
        folder with other files is refused, so a run never deletes a user's files.
    command : str
        Recorded in the manifest.
    """
    out = check_out_dir(path, option)
    known = tuple(known)
    if out.is_dir() and not _is_replaceable(out, known):
        raise InputError(f"{option} {str(path)!r} holds files that are not an ecd-opt run; "
                         "choose a new or empty folder")
    _anc, missing = _existing_ancestor(out.parent, option)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{option} {str(path)!r}: cannot create {str(out.parent)!r} "
                         f"({exc.strerror or exc})") from None
    stage: Path | None = None
    try:
        with _lock(out, option):
            stage = Path(tempfile.mkdtemp(prefix=_STAGE_PREFIX, dir=out.parent))
            yield stage
            _interrupt.check()  # a Ctrl-C that a CasADi call swallowed: commit nothing
            if out.is_dir() and not _is_replaceable(out, known):  # changed while we worked
                raise InputError(f"{option} {str(path)!r} now holds files that are not an "
                                 "ecd-opt run; the results were not written")
            _write_manifest(stage, command)
            os.chmod(stage, 0o777 & ~_umask())
            _swap(stage, out)
            stage = None
    except BaseException:
        if stage is not None:
            shutil.rmtree(stage, ignore_errors=True)
        for folder in reversed(missing):  # only the ones this run created, if still empty
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise


@contextlib.contextmanager
def lock_folder(path: str | os.PathLike[str], *, option: str = "--out") -> Iterator[Path]:
    """Check ``path`` and hold its exclusive lock; yield it absolute (written in place).

    For outputs that are appended to and resumed (a sweep's journal), which
    cannot be swapped in as a whole: a second concurrent run into the same
    folder still fails at once with :class:`InputError`.
    """
    out = check_out_dir(path, option)
    _anc, missing = _existing_ancestor(out.parent, option)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{option} {str(path)!r}: cannot create {str(out.parent)!r} "
                         f"({exc.strerror or exc})") from None
    try:
        with _lock(out, option):
            yield out
    finally:
        if not out.exists():
            for folder in reversed(missing):
                with contextlib.suppress(OSError):
                    folder.rmdir()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _write_manifest(stage: Path, command: str) -> None:
    files = sorted(p for p in stage.rglob("*") if p.is_file())
    manifest = {
        "run_id": uuid.uuid4().hex, "command": command, "complete": True,
        "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "files": {str(p.relative_to(stage)): _sha256(p) for p in files},
    }
    (stage / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")


def _swap(stage: Path, out: Path) -> None:
    """Rename ``stage`` to ``out``; an existing ``out`` is moved aside, then removed."""
    old: Path | None = None
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=_OLD_PREFIX, dir=out.parent))
        os.replace(out, old / "run")
    try:
        os.replace(stage, out)
    except BaseException:
        if old is not None:  # put the earlier run back
            os.replace(old / "run", out)
            old.rmdir()
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
