"""Animated stick figure of one cycle, with the joint powers as bars beside it.

Notation
--------
``q`` [rad] (n x M) relative joint angles of ``n`` joints sampled over one
period at equally spaced times ``t`` [s]; ``l1``, ``l2`` [m] the link
lengths of two links, or ``lengths = (l_1, ..., l_n)`` of any arm; shoulder
at the origin, the end of link ``i`` at ``p_(i-1) + l_i (cos s_i, sin s_i)``
with ``s_i = q_1 + ... + q_i`` (two links: elbow at ``l1 (cos q1, sin q1)``,
end effector ``elbow + l2 (cos(q1+q2), sin(q1+q2))``); ``power`` [W]
(n x M) the joint powers ``tau_i dq_i``.
Playback is real time: the frame count and delay are chosen so that
``frames * delay`` matches the period to within about 1% (GIF delays are
whole multiples of 10 ms).
"""

from __future__ import annotations

import base64
import contextlib
import io
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, HTMLWriter, PillowWriter
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from .._io import atomic_path
from ..errors import InputError
from ._arm import arm_points, link_lengths
from ._offline import offline_page

__all__ = ["animate_cycle", "save_gif", "write_cycle_gif", "write_cycle_html",
           "write_cycle_animations",
           "realtime_frames", "GIF_SIZE_IN", "GIF_DPI"]

#: size of the GIF figure [in]; at :data:`GIF_DPI` this is 800 x 480 px
GIF_SIZE_IN: tuple[float, float] = (8.0, 4.8)
#: resolution of the GIF [dots per inch]
GIF_DPI = 100
_DELAYS_MS = (40, 50, 80, 100)  # whole centiseconds with an exact fps = 1000 / delay
_MAX_FRAMES = 150
#: colours of the joints' power bars (the first two: those of the two-link arm)
_BAR_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def _period(t: np.ndarray) -> float:
    return float(t[-1] + (t[1] - t[0])) if t.size > 1 else 1.0


def realtime_frames(period: float, max_frames: int = _MAX_FRAMES) -> tuple[int, int]:
    """Frame count and delay [ms] that play ``period`` [s] in real time.

    Parameters
    ----------
    period : float
        Cycle period [s], > 0.
    max_frames : int
        Upper bound on the frame count.

    Returns
    -------
    tuple of (int, int)
        ``(frames, delay_ms)`` with ``delay_ms`` in 40, 50, 80, 100 and
        ``frames * delay_ms / 1000`` closest to ``period`` (at least 8 frames).
    """
    best: tuple[float, int, int] | None = None
    for d in _DELAYS_MS:
        n = int(np.clip(round(1000.0 * period / d), 8, max_frames))
        err = abs(n * d / 1000.0 - period) / period
        if best is None or err < best[0] - 1e-12:
            best = (err, n, d)
    assert best is not None
    return best[1], best[2]


def _drawing(q: ArrayLike, l1: float | None, l2: float | None,
             lengths: Sequence[float] | None) -> tuple[np.ndarray, tuple[float, ...]]:
    """The joint angles (n x M) and link lengths of an animation."""
    qq = np.atleast_2d(np.asarray(q, dtype=float))
    return qq, link_lengths(l1, l2, lengths, qq.shape[0])


def _task_points(A: Sequence[float] | None, B: Sequence[float] | None
                 ) -> tuple[Sequence[float], Sequence[float]]:
    """``(A, B)``, both required."""
    if A is None or B is None:
        raise InputError("A, B: the task points [m] are required")
    return A, B


def animate_cycle(
    t: ArrayLike,
    q: ArrayLike,
    l1: float | None = None,
    l2: float | None = None,
    A: Sequence[float] | None = None,
    B: Sequence[float] | None = None,
    *,
    lengths: Sequence[float] | None = None,
    power: ArrayLike | None = None,
    frames: int | None = None,
    interval_ms: float | None = None,
    ax: Axes | None = None,
    power_ax: Axes | None = None,
) -> FuncAnimation:
    """A stick-figure animation of the arm over one cycle.

    Parameters
    ----------
    t, q : array_like
        Times [s] (M,) and joint angles [rad] (n, M) of one period.
    l1, l2 : float, optional
        Link lengths [m] of two links.
    A, B : pair of float
        Task points [m], drawn as markers (required).
    lengths : sequence of float, optional
        Instead of ``l1``, ``l2``: one length per link [m], for any arm
        (``animate_cycle(t, q, A=A, B=B, lengths=(l_1, ..., l_n))``).
    power : array_like (n, M), optional
        Joint powers [W], shown as one bar per joint beside the arm.
    frames : int, optional
        Number of frames (samples picked evenly from the M); default the
        real-time count of :func:`realtime_frames`.
    interval_ms : float, optional
        Delay between frames [ms]; default real time (period / frames).
    ax : matplotlib.axes.Axes, optional
        Axes of the arm (default: a new :data:`GIF_SIZE_IN` figure with a
        power panel when ``power`` is given).
    power_ax : matplotlib.axes.Axes, optional
        Axes of the power bars (with ``ax``).

    Returns
    -------
    matplotlib.animation.FuncAnimation
        The animation (axes in metres, the time in the corner).
    """
    t = np.asarray(t, dtype=float)
    qq, links = _drawing(q, l1, l2, lengths)
    AB = _task_points(A, B)
    period = _period(t)
    n = realtime_frames(period)[0] if frames is None else int(frames)
    fig, draw, _, _ = _scene(t, qq, links, AB, power, n, ax, power_ax)
    delay = 1000.0 * period / n if interval_ms is None else interval_ms
    return FuncAnimation(fig, draw, frames=n, interval=delay, blit=True)


def _scene(t: np.ndarray, q: np.ndarray, lengths: tuple[float, ...],
           AB: tuple[Sequence[float], Sequence[float]], power: ArrayLike | None, n: int,
           ax: Axes | None, power_ax: Axes | None) -> tuple[Figure, Any, list[Any], float]:
    """Figure, frame callback, animated artists and period of the cycle animation."""
    A, B = AB
    period = _period(t)
    idx = np.linspace(0, t.size, n, endpoint=False).astype(int)
    pts = arm_points(q[:, idx], *lengths)  # (joints + 1, 2, frames)
    if ax is None:
        if power is not None:
            new, (ax, power_ax) = plt.subplots(1, 2, figsize=GIF_SIZE_IN, width_ratios=(3, 1.3))
            new.subplots_adjust(left=0.09, right=0.97, bottom=0.12, top=0.92, wspace=0.35)
        else:
            new, ax = plt.subplots(figsize=(GIF_SIZE_IN[1], GIF_SIZE_IN[1]))
            new.subplots_adjust(left=0.15, right=0.97, bottom=0.12, top=0.95)
    parent = ax.figure
    fig = parent if isinstance(parent, Figure) else parent.figure  # root of a sub-figure
    r = 1.05 * sum(lengths)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.3, alpha=0.5)
    e_all = arm_points(q, *lengths)[-1]
    ax.plot(e_all[0], e_all[1], color="0.7", lw=0.8)
    ax.plot([A[0]], [A[1]], "o", color="tab:green")
    ax.plot([B[0]], [B[1]], "s", color="tab:red")
    ax.annotate("A", (A[0], A[1]), xytext=(6, -12), textcoords="offset points")
    ax.annotate("B", (B[0], B[1]), xytext=(6, 4), textcoords="offset points")
    (arm,) = ax.plot([], [], "o-", color="tab:blue", lw=3)
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes)
    artists: list[Any] = [arm, label]
    bars = None
    if power is not None and power_ax is not None:
        P = np.atleast_2d(np.asarray(power, dtype=float))[:, idx]
        lim = 1.1 * max(float(np.max(np.abs(P))), 1e-9)
        joints = P.shape[0]
        bars = power_ax.bar([f"joint {i + 1}" for i in range(joints)], [0.0] * joints,
                            color=[_BAR_COLORS[i % len(_BAR_COLORS)] for i in range(joints)])
        power_ax.set_ylim(-lim, lim)
        power_ax.axhline(0.0, color="0.5", lw=0.6)
        power_ax.set_ylabel("joint power tau dq [W]")
        power_ax.set_title("motor power", fontsize="medium")
        artists += list(bars)

    def draw(k: int) -> tuple[Any, ...]:
        arm.set_data([0.0, *pts[1:, 0, k]], [0.0, *pts[1:, 1, k]])
        label.set_text(f"t = {t[idx[k]]:.2f} s of T = {period:.2f} s")
        if bars is not None:
            for b, h in zip(bars, P[:, k]):
                b.set_height(h)
        return tuple(artists)

    return fig, draw, artists, period


def _render_frames(fig: Figure, draw: Any, artists: list[Any], n: int, dpi: int
                   ) -> list[Any]:
    """RGB frames of the animation by blitting: one full draw, then only the artists."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    fig.set_dpi(dpi)
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    for art in artists:
        art.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    renderer = canvas.get_renderer()
    frames = []
    for k in range(n):
        canvas.restore_region(background)
        for art in draw(k):
            art.draw(renderer)
        rgba = np.asarray(canvas.buffer_rgba())
        frames.append(Image.fromarray(rgba[..., :3].copy()))
    return frames


def _paletted(frames: list[Any]) -> list[Any]:
    """The frames mapped to one shared 255-colour palette (no dithering).

    The palette comes from a strip of the first, middle and last frames
    (the background is common to all, only the arm and the bars move);
    mapping each frame to a fixed palette is about 50 times faster than
    Pillow's per-frame adaptive quantisation and gives a smaller GIF.
    """
    from PIL import Image

    pick = sorted({0, len(frames) // 2, len(frames) - 1})
    w, h = frames[0].size
    strip = Image.new("RGB", (w, h * len(pick)))
    for j, k in enumerate(pick):
        strip.paste(frames[k], (0, h * j))
    pal = strip.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    return [im.quantize(palette=pal, dither=Image.Dither.NONE) for im in frames]


def save_gif(anim: FuncAnimation, path: str | os.PathLike[str], *, fps: int = 10,
             dpi: int = 60) -> Path:
    """Write the animation as a GIF atomically (temp file renamed into place).

    Parameters
    ----------
    anim : matplotlib.animation.FuncAnimation
        The animation.
    path : path-like
        Target file.
    fps : int
        Frames per second.
    dpi : int
        Resolution [dots per inch].

    Returns
    -------
    Path
        ``path``.
    """
    with atomic_path(path, suffix=".gif") as tmp:
        anim.save(str(tmp), writer=PillowWriter(fps=fps), dpi=dpi)
    return Path(path)


def write_cycle_gif(
    path: str | os.PathLike[str],
    t: ArrayLike,
    q: ArrayLike,
    l1: float | None = None,
    l2: float | None = None,
    A: Sequence[float] | None = None,
    B: Sequence[float] | None = None,
    *,
    lengths: Sequence[float] | None = None,
    power: ArrayLike | None = None,
    frames: int | None = None,
    dpi: int = GIF_DPI,
) -> Path:
    """Animate one cycle and save it as a GIF (frames blitted, figure closed).

    Parameters
    ----------
    path : path-like
        Target ``.gif``.
    t, q, l1, l2, A, B, lengths, power
        As in :func:`animate_cycle`.
    frames : int, optional
        Frame count (default: real time, :func:`realtime_frames`).
    dpi : int
        Resolution; the default gives 800 x 480 px with ``power``.

    Returns
    -------
    Path
        ``path``. The GIF plays the cycle in real time (to about 1%).
    """
    qq, links = _drawing(q, l1, l2, lengths)
    AB = _task_points(A, B)
    with _cycle_frames(t, qq, links, AB, power, dpi, frames) as (_, images, delay):
        return _save_gif(path, images, delay)


@contextlib.contextmanager
def _cycle_frames(t: ArrayLike, q: np.ndarray, lengths: tuple[float, ...],
                  AB: tuple[Sequence[float], Sequence[float]], power: ArrayLike | None,
                  dpi: int, frames: int | None = None
                  ) -> Iterator[tuple[Figure, list[Any], int]]:
    """The figure, the paletted frames and the delay [ms] of one cycle (figure closed after).

    Real time by default (:func:`realtime_frames`); ``frames`` sets the count.
    """
    tt = np.asarray(t, dtype=float)
    period = _period(tt)
    n, delay = realtime_frames(period)
    if frames is not None:
        n, delay = int(frames), max(int(round(100.0 * period / int(frames))) * 10, 20)
    fig, draw, artists, _ = _scene(tt, q, lengths, AB, power, n, None, None)
    try:
        yield fig, _paletted(_render_frames(fig, draw, artists, n, dpi)), delay
    finally:
        plt.close(fig)


def _save_gif(path: str | os.PathLike[str], images: list[Any], delay: int) -> Path:
    with atomic_path(path, suffix=".gif") as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=delay, loop=0)
    return Path(path)


class _FrameHTMLWriter(HTMLWriter):
    """matplotlib's jshtml page, fed with ready PNG frames."""

    def add_png(self, png: bytes) -> None:
        frames: list[str] = self._saved_frames  # type: ignore[attr-defined]
        frames.append(base64.encodebytes(png).decode("ascii"))


def write_cycle_html(
    path: str | os.PathLike[str],
    t: ArrayLike,
    q: ArrayLike,
    l1: float | None = None,
    l2: float | None = None,
    A: Sequence[float] | None = None,
    B: Sequence[float] | None = None,
    *,
    lengths: Sequence[float] | None = None,
    power: ArrayLike | None = None,
    dpi: int = 80,
) -> Path:
    """Save the cycle animation as a self-contained HTML page (matplotlib's jshtml player,
    its icons inline: it plays offline).

    Parameters
    ----------
    path : path-like
        Target ``.html``.
    t, q, l1, l2, A, B, lengths, power
        As in :func:`animate_cycle`.
    dpi : int
        Resolution of the embedded frames.

    Returns
    -------
    Path
        ``path``; the page plays in real time (its frame interval is the
        period over the frame count).
    """
    qq, links = _drawing(q, l1, l2, lengths)
    AB = _task_points(A, B)
    with _cycle_frames(t, qq, links, AB, power, dpi) as (fig, images, delay):
        return _save_html(path, fig, images, delay, dpi)


def _save_html(path: str | os.PathLike[str], fig: Figure, images: list[Any], delay: int,
               dpi: int) -> Path:
    with atomic_path(path, suffix=".html") as tmp:
        writer = _FrameHTMLWriter(fps=1000 // delay, embed_frames=True,
                                  default_mode="loop", embed_limit=200.0)
        writer.setup(fig, tmp, dpi=dpi)
        for im in images:
            buf = io.BytesIO()
            # zlib level 3: 84 frames in 0.18 s instead of 0.43 s at the default 6, the
            # page 21% larger
            im.save(buf, format="PNG", compress_level=3)
            writer.add_png(buf.getvalue())
        writer.finish()
        body = offline_page(tmp.read_text(encoding="utf-8"))  # plays without a network
        tmp.write_text("<!DOCTYPE html>\n<html>\n<head><meta charset=\"utf-8\">"
                       "<title>ecd-opt: one cycle</title></head>\n<body>\n"
                       f"{body}\n</body>\n</html>\n", encoding="utf-8")
    return Path(path)


def write_cycle_animations(
    gif_path: str | os.PathLike[str],
    html_path: str | os.PathLike[str],
    t: ArrayLike,
    q: ArrayLike,
    l1: float | None = None,
    l2: float | None = None,
    A: Sequence[float] | None = None,
    B: Sequence[float] | None = None,
    *,
    lengths: Sequence[float] | None = None,
    power: ArrayLike | None = None,
    dpi: int = GIF_DPI,
) -> tuple[Path, Path]:
    """The GIF and the HTML page of one cycle from one rendering of the frames.

    The same as :func:`write_cycle_gif` and :func:`write_cycle_html` (both
    at ``dpi``, real time), at the cost of drawing the frames once.

    Parameters
    ----------
    gif_path, html_path : path-like
        Targets ``.gif`` and ``.html``.
    t, q, l1, l2, A, B, lengths, power
        As in :func:`animate_cycle`.
    dpi : int
        Resolution of both; the default gives 800 x 480 px with ``power``.

    Returns
    -------
    tuple of Path
        ``(gif_path, html_path)``.
    """
    qq, links = _drawing(q, l1, l2, lengths)
    AB = _task_points(A, B)
    with _cycle_frames(t, qq, links, AB, power, dpi) as (fig, images, delay):
        return _save_gif(gif_path, images, delay), _save_html(html_path, fig, images, delay,
                                                              dpi)
