"""Per-joint settings of a chain: one value for all joints, or one per joint.

Reference: the two-link settings (unchanged for two joints) and the rule of
``ecd_opt._validate.fit_joints``.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt.config.core import Config
from ecd_opt.config.drive import DriveParams, drive_layout
from ecd_opt.config.springs import SpringSettings, rest_angles
from ecd_opt.errors import InputError

LINK = {"m": 1.0, "I": 0.1, "l": 0.5, "lc": 0.2}


def chain(n, **tables):
    return Config.from_dict({"arm": {"links": [LINK] * n}, **tables})


def test_two_joints_are_unchanged():
    assert Config().drive == DriveParams() and Config().drive.R == (1.0, 1.0)
    assert Config().drive.to_vector().shape == (19,)
    assert drive_layout(2)[1] == 19 and drive_layout(3)[1] == 27


def test_one_value_fits_any_chain_and_lists_give_one_per_joint():
    c = chain(3, drive={"R": [1.0, 2.0, 3.0], "viscous": 0.1},
              springs={"stiffness_max": 20.0})
    assert c.drive.R == (1.0, 2.0, 3.0) and c.drive.k == (0.1,) * 3
    assert c.drive.viscous == (0.1,) * 3 and c.drive.to_vector().shape == (27,)
    idx, _ = drive_layout(3)
    np.testing.assert_array_equal(c.drive.to_vector()[idx["R"]], [1.0, 2.0, 3.0])
    assert c.springs.stiffness_max == (20.0,) * 3 and len(c.springs.rest_range) == 3


@pytest.mark.parametrize("tables,needle", [
    ({"drive": {"R": [1.0, 2.0]}}, "drive.R has 2 entries but the arm has 3 joints"),
    ({"drive": {"R": [1.0, 2.0, 3.0, 4.0]}}, "drive.R has 4 entries but the arm has 3"),
    ({"springs": {"stiffness": [1.0, 2.0]}}, "springs.stiffness has 2 entries"),
    ({"drive": {"R": [1.0, 2.0, 3.0], "k": [0.1, 0.2]}}, "drive.k has 2 entries"),
])
def test_a_list_of_the_wrong_length_names_the_key(tables, needle):
    with pytest.raises(InputError, match=needle):
        chain(3, **tables)


def test_a_three_entry_list_is_refused_for_the_two_link_arm():
    with pytest.raises(InputError, match="drive.R has 3 entries but the arm has 2 joints"):
        Config.from_dict({"drive": {"R": [1.0, 2.0, 3.0]}})


def test_springs_of_a_chain():
    s = SpringSettings(stiffness=[1.0, 2.0, 3.0], rest=[0.1, 0.2, 0.3])
    np.testing.assert_allclose(s.fixed_vector(3), [1, 2, 3, 0.1, 0.4, 0.9])
    np.testing.assert_allclose(rest_angles(s.fixed_vector(3)), [0.1, 0.2, 0.3])
    assert np.isnan(rest_angles([0.0, 1.0, 0.0, 0.5])[0])
    with pytest.raises(InputError, match="springs.rest must have as many entries"):
        SpringSettings(stiffness=[1.0, 2.0, 3.0], rest=[0.1, 0.2])
