"""Output destinations: checked before any work, written as one unit (private).

Notation
--------
``D`` the output folder of a run (``--out D``). Everything the package
keeps in ``D`` besides the results is named ``.ecd-opt-*``:

- ``.ecd-opt-run.json`` (:data:`MANIFEST`), the *manifest* of a single run
  (``solve``, ``classify``, ``reproduce``): its command and its files with
  their SHA-256. It is written last; a folder without it holds no complete run.
- ``.ecd-opt-sweep.json`` (:data:`SWEEP_MANIFEST`): the files a sweep wrote
  in ``D`` (its journal, tables and figures), written before them.
- ``.ecd-opt.lock`` (:data:`LOCK_NAME`): the exclusive ``flock`` held from
  before the work to the end, so a second concurrent run into ``D`` fails
  at once with :class:`~ecd_opt.errors.InputError`. It lives in ``D``
  itself, so every spelling of the folder (``/data/D``, ``//data/D``, a
  link to it) takes the same lock.
- ``.ecd-opt-stage-<random>/``: the *stage* a single run writes into.
- ``.ecd-opt-tmp-*``: a file being written atomically (:mod:`ecd_opt._io`).

Rules (checked before the work, again under the lock, and again before
the commit):

- a run replaces only what its own manifest lists: anything else in ``D``
  (a user's file or folder, another command's run) makes it refuse with an
  :class:`InputError` that names the first such entry;
- single runs and sweeps never share a folder;
- a single run's files move from the stage into ``D`` one by one (each an
  atomic rename over the old file), the files only the old run had are
  removed, and the manifest moves last: a reader of ``D/result.json`` sees
  the old file or the new one, never none, and ``D`` itself is never
  renamed (so it may be a mount point). ``SIGINT`` and ``SIGTERM`` wait
  until the moves are done;
- a stage or a lock left by a killed run (its owner is gone: the lock is
  free) is cleaned up by the next run into ``D``: a stage whose manifest
  was written is moved in (its run was complete), any other is removed.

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
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

from . import _interrupt
from ._io import TMP_PREFIX, write_text
from .errors import InputError

__all__ = ["MANIFEST", "SWEEP_MANIFEST", "LOCK_NAME", "run_folder", "lock_folder",
           "check_out_dir", "check_run_folder", "foreign_entries", "check_figure_path",
           "FIGURE_FORMATS"]

MANIFEST = ".ecd-opt-run.json"
SWEEP_MANIFEST = ".ecd-opt-sweep.json"
LOCK_NAME = ".ecd-opt.lock"
_STAGE_PREFIX = ".ecd-opt-stage-"
_PROBE_PREFIX = ".ecd-opt-probe-"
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
        fd, tmp = tempfile.mkstemp(prefix=_PROBE_PREFIX, dir=folder)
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
    or a folder that cannot be written (an existing ``path`` itself, else
    the folder it would be created in).
    """
    out = _resolve(path, option)
    _check_names(out, Path(out.anchor), option)
    if out.exists() and not out.is_dir():
        raise InputError(f"{option} {str(path)!r} exists and is not a folder")
    cwd = Path(os.path.abspath(os.getcwd()))
    if cwd == out or out in cwd.parents:
        raise InputError(f"{option} {str(path)!r} is the current folder or holds it; name a "
                         "folder of its own for the results")
    if out.is_dir():
        _probe(out, option, out)  # the run writes inside the folder
        return out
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


# -- what is in a folder -----------------------------------------------------------------

def _is_own(entry: os.DirEntry[str]) -> bool:
    """A top-level entry of the package's own bookkeeping (lock, stage, temporary file)."""
    name = entry.name
    if entry.is_symlink():
        return False
    if entry.is_dir():
        return name.startswith(_STAGE_PREFIX)
    return name == LOCK_NAME or name.startswith((TMP_PREFIX, _PROBE_PREFIX))


def foreign_entries(folder: Path, allowed: Iterable[str]) -> list[str]:
    """Entries of ``folder`` (recursively) that are neither in ``allowed`` nor the package's own.

    ``allowed`` holds file paths relative to ``folder`` (``/``-separated); a
    folder is allowed when it holds an allowed file. Links are never
    followed; a link, or a folder where an allowed file should be, is foreign.

    Returns
    -------
    list of str
        Relative paths, folders with a trailing ``/``, in a stable order.
    """
    files = set(allowed)
    dirs = {"/".join(parts[:i]) for f in files for parts in [f.split("/")]
            for i in range(1, len(parts))}
    bad: list[str] = []

    def walk(path: Path, rel: str) -> None:
        try:
            entries = sorted(os.scandir(path), key=lambda e: e.name)
        except OSError as exc:
            bad.append(f"{rel or '.'} (unreadable: {exc.strerror or exc})")
            return
        for e in entries:
            r = f"{rel}/{e.name}" if rel else e.name
            if not rel and _is_own(e):
                continue
            if e.is_dir(follow_symlinks=False):
                if r in dirs:
                    walk(Path(e.path), r)
                else:
                    bad.append(r + "/")
            elif not (e.is_file(follow_symlinks=False) and r in files):
                bad.append(r)

    if folder.is_dir():
        walk(folder, "")
    return bad


def _read_manifest(path: Path, option: str, out: Path) -> dict[str, Any] | None:
    """The parsed manifest ``path`` (``None`` if absent); a damaged one is an InputError."""
    if not path.exists():
        return None
    try:
        man = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        man = None
    if (not isinstance(man, dict) or not isinstance(man.get("files"), dict)
            or not all(_is_inside(k) for k in man["files"])):
        raise InputError(f"{option} {str(out)!r}: its {path.name} is damaged, so which files "
                         "are an ecd-opt run's is unknown; choose another folder")
    return man


def _is_inside(rel: Any) -> bool:
    """A manifest entry: a relative ``/``-path inside the folder (no ``..``, not absolute)."""
    if not isinstance(rel, str) or not rel or rel.startswith("/") or "\\" in rel:
        return False
    parts = rel.split("/")
    return all(p not in ("", ".", "..") for p in parts) and parts[0] != MANIFEST


def _stages(out: Path) -> list[Path]:
    try:
        return sorted(p for p in out.iterdir()
                      if p.name.startswith(_STAGE_PREFIX) and p.is_dir() and not p.is_symlink())
    except OSError:
        return []


def _refuse(option: str, out: Path, bad: list[str], when: str) -> None:
    more = f" and {len(bad) - 1} more" if len(bad) > 1 else ""
    raise InputError(f"{option} {str(out)!r} {when}{bad[0]!r}{more}, which no ecd-opt run "
                     "there wrote (a run replaces only the files its manifest lists): move "
                     "it away or choose another folder")


def check_run_folder(out: Path, *, option: str = "--out", command: str = "",
                     when: str = "holds ") -> None:
    """Raise :class:`InputError` unless a single run of ``command`` may write into ``out``.

    ``out`` may be absent, empty (but for the package's own entries), or
    hold an earlier run of the same command and nothing else (see the
    module docstring).
    """
    if not out.is_dir():
        return
    if (out / SWEEP_MANIFEST).exists():
        raise InputError(f"{option} {str(out)!r} holds an ecd-opt sweep; a single run never "
                         "writes into a sweep's folder: choose another folder")
    man = _read_manifest(out / MANIFEST, option, out)
    allowed: set[str] = set()
    if man is not None:
        earlier = str(man.get("command") or "")
        if command and earlier and earlier != command:
            raise InputError(f"{option} {str(out)!r} holds a run of ecd-opt {earlier}; a "
                             f"{command} run replaces only an earlier {command} run: choose "
                             "another folder")
        allowed |= set(man["files"]) | {MANIFEST}
    for stage in _stages(out):  # a complete run that was being moved in (see _recover)
        staged = _read_manifest(stage / MANIFEST, option, out)
        if staged is not None:
            allowed |= set(staged["files"])
    bad = foreign_entries(out, allowed)
    if bad:
        _refuse(option, out, bad, when)


# -- creating, locking, cleaning up ------------------------------------------------------

def _make_dirs(out: Path, option: str) -> list[Path]:
    """Create ``out`` and its missing parents; return the ones created (top first)."""
    _anc, missing = _existing_ancestor(out, option)
    created: list[Path] = []
    try:
        for folder in missing:
            try:
                folder.mkdir()
            except FileExistsError:
                continue
            created.append(folder)
    except OSError as exc:
        _remove_created(created)
        raise InputError(f"{option} {str(out)!r}: cannot create {str(folder)!r} "
                         f"({exc.strerror or exc})") from None
    return created


def _remove_created(created: list[Path]) -> None:
    """Remove the folders this run created, deepest first, where they are empty."""
    for folder in reversed(created):
        with contextlib.suppress(OSError):
            folder.rmdir()


@contextlib.contextmanager
def _lock(out: Path, option: str) -> Iterator[None]:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock, the checks still apply
        yield
        return
    lock_path = out / LOCK_NAME
    while True:
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        except OSError as exc:
            raise InputError(f"{option} {str(out)!r}: cannot create its lock file "
                             f"({exc.strerror or exc})") from None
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


def _remove_stale_files(out: Path) -> None:
    """Remove temporary files a killed run left at the top of ``out`` (under the lock)."""
    with contextlib.suppress(OSError):
        for p in out.iterdir():
            if p.name.startswith((TMP_PREFIX, _PROBE_PREFIX)) and p.is_file() \
                    and not p.is_symlink():
                with contextlib.suppress(OSError):
                    p.unlink()


def _recover(out: Path, keep: Path | None, option: str) -> None:
    """Under the lock: finish or remove the stages of runs whose owner is gone.

    A stage with a (readable) manifest was complete and being moved in: the
    move is finished. Any other stage is removed. A move that cannot be
    finished (a user's folder where a file goes) raises :class:`InputError`
    and leaves the stage.
    """
    _remove_stale_files(out)
    for stage in _stages(out):
        if stage == keep:
            continue
        complete = False
        with contextlib.suppress(InputError):
            complete = _read_manifest(stage / MANIFEST, option, out) is not None
        if complete:
            _install(stage, out)
        else:
            shutil.rmtree(stage, ignore_errors=True)


@contextlib.contextmanager
def run_folder(path: str | os.PathLike[str], *, option: str = "--out",
               known: Iterable[str] = (), command: str = "") -> Iterator[Path]:
    """Lock ``path`` and yield a fresh staging folder; on success its files replace the run.

    Call it before the work: ``path`` is checked (see the module docstring),
    the lock is taken at once (a concurrent run into the same folder raises
    :class:`InputError`), and the stage is created inside ``path``. The
    caller writes every file of the run into the yielded folder. On normal
    exit the manifest is written and the files are moved into ``path``
    (the earlier run's files that the new run does not have are removed). On
    any exception (including ``KeyboardInterrupt``) the stage, and any
    folders created for it, are removed and ``path`` is left as it was.

    Parameters
    ----------
    path : path-like
        The output folder ``D``.
    option : str
        Option name used in error messages.
    known : iterable of str
        File names a run of this command may write (documentation only: what
        a run may replace is decided by the manifest in ``path``).
    command : str
        Recorded in the manifest; a folder holding another command's run is refused.
    """
    del known  # the manifest, not a list of names, says which files are a run's
    out = check_out_dir(path, option)
    check_run_folder(out, option=option, command=command)
    created = _make_dirs(out, option)
    try:
        with _lock(out, option):
            stage: Path | None = None
            try:
                _recover(out, None, option)
                check_run_folder(out, option=option, command=command)
                stage = Path(tempfile.mkdtemp(prefix=_STAGE_PREFIX, dir=out))
                yield stage
                _interrupt.check()  # a Ctrl-C that a CasADi call swallowed: commit nothing
                check_run_folder(out, option=option, command=command,
                                 when="now holds ")  # changed while we worked
                _write_manifest(stage, command)
                with _interrupt.deferred():
                    _install(stage, out)
                stage = None
            finally:
                if stage is not None:
                    shutil.rmtree(stage, ignore_errors=True)
    except BaseException:
        _remove_created(created)
        raise


@contextlib.contextmanager
def lock_folder(path: str | os.PathLike[str], *, option: str = "--out",
                check: Callable[[Path], None] | None = None) -> Iterator[Path]:
    """Check ``path``, create it and hold its exclusive lock; yield it absolute.

    For outputs written in place and resumed (a sweep's journal), which are
    not moved in as a whole: a second concurrent run into the same folder
    still fails at once with :class:`InputError`. ``check(folder)`` is called
    before anything is created and again under the lock (it raises
    :class:`InputError` for a folder the caller must not write into).
    Folders created here are removed again if they are still empty at the end.
    """
    out = check_out_dir(path, option)
    if check is not None:
        check(out)
    created = _make_dirs(out, option)
    try:
        with _lock(out, option):
            _remove_stale_files(out)
            if check is not None:
                check(out)
            yield out
    finally:
        _remove_created(created)


def _write_manifest(stage: Path, command: str) -> None:
    files = sorted(p for p in stage.rglob("*") if p.is_file() and p.name != MANIFEST)
    manifest = {
        "run_id": uuid.uuid4().hex, "command": command, "complete": True,
        "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "files": {p.relative_to(stage).as_posix(): _sha256(p) for p in files},
    }
    write_text(stage / MANIFEST, json.dumps(manifest, indent=2) + "\n")  # whole or absent


def _install(stage: Path, out: Path) -> None:
    """Move the files of the complete ``stage`` into ``out``, the manifest last.

    Each move is one rename over the old file; files of the earlier run
    that the new one lacks are removed before the new manifest arrives. A
    file already moved (a stage whose move was cut short) is skipped.
    """
    new = [r for r in json.loads((stage / MANIFEST).read_text(encoding="utf-8"))["files"]
           if _is_inside(r)]
    try:
        old = json.loads((out / MANIFEST).read_text(encoding="utf-8"))["files"]
        old = {r for r in old if _is_inside(r)}
    except (OSError, ValueError, KeyError, TypeError):
        old = set()
    for rel in new:
        src, dst = stage / rel, out / rel
        if not src.is_file() or src.is_symlink():
            continue  # moved before the interruption
        dst.parent.mkdir(parents=True, exist_ok=True)
        if dst.is_dir() and not dst.is_symlink():  # a folder of the earlier run: only if all its
            inside = {p.relative_to(out).as_posix() for p in dst.rglob("*") if not p.is_dir()}
            if not inside <= old:
                raise InputError(f"{str(dst)!r} holds files that no ecd-opt run there wrote; "
                                 "the new run's files were not moved in")
            shutil.rmtree(dst)
        os.replace(src, dst)
    for rel in sorted(old - set(new)):
        target = out / rel
        with contextlib.suppress(FileNotFoundError, IsADirectoryError, NotADirectoryError):
            target.unlink()
        parent = target.parent
        while parent != out and out in parent.parents:
            try:
                parent.rmdir()
            except OSError:
                break
            parent = parent.parent
    os.replace(stage / MANIFEST, out / MANIFEST)
    shutil.rmtree(stage, ignore_errors=True)
