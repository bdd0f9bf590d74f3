"""The task of a chain: postures given (checked by forward kinematics) or, for three links,
from the tip's orientation. Reference: forward kinematics of the returned postures."""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt.config.core import Config
from ecd_opt.errors import InputError
from ecd_opt.task import Task, chain_tip

LINKS = [{"m": 1.0, "I": 0.1, "l": 0.6, "lc": 0.3}, {"m": 1.0, "I": 0.1, "l": 0.7, "lc": 0.3},
         {"m": 0.5, "I": 0.05, "l": 0.4, "lc": 0.2}]


def _cfg(n=3, **task):
    return Config.from_dict({"arm": {"links": LINKS[:n] if n <= 3 else LINKS + LINKS[:n - 3]},
                             "task": task})


@pytest.mark.parametrize("elbow", [1, -1])
def test_three_links_from_the_tip_orientation(elbow):
    cfg = _cfg(A=[1.0, -0.8], B=[1.0, 0.4], phi_A=-1.0, phi_B=0.5, elbow=elbow)
    qA, qB = cfg.task.joint_endpoints(cfg.arm)
    lengths = [link["l"] for link in LINKS]
    np.testing.assert_allclose(chain_tip(qA, lengths), [1.0, -0.8], atol=1e-12)
    np.testing.assert_allclose(chain_tip(qB, lengths), [1.0, 0.4], atol=1e-12)
    assert np.cos(qA.sum()) == pytest.approx(np.cos(-1.0)) and np.sign(qA[1]) == elbow
    assert np.all(np.abs(qB - qA) <= np.pi)  # no needless full turn


def test_given_postures_are_checked_and_used():
    lengths = [link["l"] for link in LINKS]
    qA, qB = [-1.2, 1.5, -1.0], [-0.4, 1.1, 0.2]
    A, B = chain_tip(qA, lengths), chain_tip(qB, lengths)
    cfg = _cfg(A=list(A), B=list(B), qA=qA, qB=qB)
    got = cfg.task.joint_endpoints(cfg.arm)
    np.testing.assert_array_equal(got[0], qA)
    np.testing.assert_array_equal(got[1], qB)
    bad = _cfg(A=list(A), B=list(B), qA=[0.0, 0.0, 0.0], qB=qB)
    with pytest.raises(InputError, match=r"task.qA puts the tip at \(1.7, 0\) m"):
        bad.task.joint_endpoints(bad.arm)


@pytest.mark.parametrize("task,needle", [
    ({"qA": [0.0, 0.0, 0.0]}, "task.qA and task.qB go together"),
    ({"phi_A": 0.0}, "task.phi_A and task.phi_B go together"),
    ({"qA": [0.0] * 3, "qB": [0.0] * 3, "phi_A": 0.0, "phi_B": 0.0}, "not both"),
    ({"qA": [0.0] * 3, "qB": [0.0] * 4}, "one angle per joint"),
])
def test_bad_posture_keys_name_the_field(task, needle):
    with pytest.raises(InputError, match=needle):
        Task(**task)


def test_a_chain_without_postures_says_what_to_give():
    with pytest.raises(InputError, match="give task.phi_A and task.phi_B"):
        cfg = _cfg()
        cfg.task.joint_endpoints(cfg.arm)
    cfg4 = _cfg(4)
    with pytest.raises(InputError, match=r"give task.qA and task.qB \(4 joint angles"):
        cfg4.task.joint_endpoints(cfg4.arm)


def test_the_two_link_arm_checks_given_postures_and_refuses_orientations():
    cfg = Config()
    qA, qB = cfg.task.joint_endpoints(cfg.arm)
    same = Config.from_dict({"task": {"qA": list(qA), "qB": list(qB)}})
    np.testing.assert_array_equal(same.task.joint_endpoints(same.arm)[0], qA)
    with pytest.raises(InputError, match="three links"):
        Config.from_dict({"task": {"phi_A": 0.0, "phi_B": 1.0}}).task.joint_endpoints(cfg.arm)
