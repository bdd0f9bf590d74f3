"""Reference numbers shared by several test files, each with where it comes from.

Imported as ``from references import ...`` (pytest puts ``tests/`` on the
path). Conventions: ``docs/conventions.md``.
"""

from __future__ import annotations

#: ``gamma_21 = E1 / E2`` at the hanging point ``q = (-pi/2, 0)`` of the paper's arm:
#: ``E1 = m1 g (H - lc1) = 9.81 * 1.64``, ``E2 = m2 g (H - l1 - lc2) = 9.81 * 0.75``
#: (docs/conventions.md section 6; the paper's 1.64 / 0.75)
GAMMA_21 = 1.64 / 0.75

#: the paper's printed second-variation matrices at ``q = (-pi/2, 0)`` (section 6)
PAPER_P = ((0.051, 0.040), (0.040, 0.033))
PAPER_Q = ((0.298, 0.076), (0.076, 0.076))
#: exact ``P12 = 1.2625 / (2 * 16.0884)``: the paper's 0.040 is a rounding slip
P12_EXACT = 1.2625 / (2 * 16.0884)

#: useful work of the default task: 5 N lifted from A = (1, -0.8) m to B = (1, 0.4) m [J]
W_OUT_DEFAULT = 6.0

#: ratios E1/E2 of the four static extremals of the paper's arm (largest first)
STATIC_RATIOS = (2.186667, 1.312, 0.834043, 0.687719)
