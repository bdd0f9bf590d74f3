"""The HTML player of an animation without any download: its icons inline.

Notation
--------
matplotlib's ``jshtml`` page (:class:`matplotlib.animation.HTMLWriter`)
draws its buttons with Font Awesome icons fetched from a CDN, blank offline.
:func:`offline_page` drops that stylesheet link and puts a small inline SVG
(16 x 16 units, ``currentColor``) in place of each ``<i class="fa ...">``.
"""

from __future__ import annotations

import re

__all__ = ["offline_page", "ICONS"]

#: SVG path of each player icon (Font Awesome's name; ``-flip``: mirrored)
ICONS: dict[str, str] = {
    "fa-minus": "M3 7h10v2H3z",
    "fa-plus": "M7 3h2v4h4v2H9v4H7V9H3V7h4z",
    "fa-play": "M4 2l10 6-10 6z",
    "fa-play-flip": "M12 2L2 8l10 6z",
    "fa-pause": "M3 2h4v12H3zM9 2h4v12H9z",
    "fa-step-forward": "M3 2l8 6-8 6zM11 2h2v12h-2z",
    "fa-step-backward": "M13 2L5 8l8 6zM3 2h2v12H3z",
    "fa-fast-forward": "M1 2l7 6-7 6zM8 2l7 6-7 6z",
    "fa-fast-backward": "M15 2L8 8l7 6zM8 2L1 8l7 6z",
}
_ICON = re.compile(r'<i class="fa (fa-[a-z-]+)( fa-flip-horizontal)?"></i>')
_REMOTE_LINK = re.compile(r'<link\b[^>]*\bhref="(?:https?:)?//[^"]*"[^>]*>\s*', re.S)


def _svg(match: re.Match[str]) -> str:
    key = match.group(1) + ("-flip" if match.group(2) else "")
    path = ICONS.get(key)
    if path is None:  # an icon of a newer template: a plain mark, never a blank button
        return "<span aria-hidden=\"true\">&#9679;</span>"
    return ('<svg width="1em" height="1em" viewBox="0 0 16 16" aria-hidden="true" '
            f'style="vertical-align:-0.125em" fill="currentColor"><path d="{path}"/></svg>')


def offline_page(html: str) -> str:
    """``html`` without remote stylesheets, its Font Awesome icons as inline SVG."""
    return _ICON.sub(_svg, _REMOTE_LINK.sub("", html))
