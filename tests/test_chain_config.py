"""Chain parameters and the ``[arm]`` table of chains: validation, layout, round trips, and
the two-link-only entry points refusing a chain with one clear message.

References: :class:`~ecd_opt.params.ArmParams` (its ranges and ``H`` rule, and its vector
order, which a chain of two links must reproduce exactly).
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt.config.core import Config, build_arm, load_config, require_two_links
from ecd_opt.errors import InputError
from ecd_opt.params import (
    PARAM_NAMES,
    ArmParams,
    ChainParams,
    LinkParams,
    chain_param_names,
    two_link_arm,
)

LINK = {"m": 1.2, "I": 0.3, "l": 0.7, "lc": 0.35}


def links(n: int) -> list[dict[str, float]]:
    return [{**LINK, "m": 1.0 + i, "l": 0.5 + 0.1 * i, "lc": 0.2 + 0.05 * i} for i in range(n)]


# --------------------------------------------------------------------------- ChainParams


@pytest.mark.parametrize("table, match", [
    ([LINK, LINK, {**LINK, "lc": 0.8}], r"arm\.links\[2\]\.lc must be in \(0, l\] = \(0, 0\.7\]"),
    ([LINK, {**LINK, "lc": 0.0}], r"arm\.links\[1\]\.lc must be in \(0, l\]"),
    ([{**LINK, "m": 0.0}, LINK], r"arm\.links\[0\]\.m must be in \[0\.001, 10000\]"),
    ([LINK, {**LINK, "I": -1.0}], r"arm\.links\[1\]\.I must be in \[1e-09, 10000\]"),
    ([LINK, {**LINK, "l": 200.0}], r"arm\.links\[1\]\.l must be in \[0\.001, 100\]"),
    ([LINK, {**LINK, "m": "2"}], r"arm\.links\[1\]\.m must be a finite number"),
    ([LINK, {**LINK, "m": True}], r"arm\.links\[1\]\.m must be a finite number"),
    ([LINK], r"arm\.links must have 2 to 6 entries, got 1"),
    ([LINK] * 7, r"arm\.links must have 2 to 6 entries, got 7"),
    ([LINK, {"m": 1, "I": 1, "l": 1}], r"arm\.links\[1\] lacks the key\(s\) lc"),
    ([LINK, {**LINK, "mass": 1}], r"unknown key\(s\) in arm\.links\[1\]: mass"),
    ([LINK, 3.0], r"arm\.links\[1\] must be a table"),
    ("links", r"arm\.links must be a list"),
])
def test_chain_params_reject_bad_links_naming_the_field(table, match):
    with pytest.raises(InputError, match=match):
        ChainParams(links=table)


def test_H_rule_and_default():
    chain = ChainParams(links=links(3))
    lengths = [k.l for k in chain.links]
    assert chain.H == sum(lengths)
    # the lowest centre-of-mass depth: max_i (l_1 + ... + l_(i-1) + lc_i)
    assert chain.h_min == max(sum(lengths[:i]) + chain.links[i].lc for i in range(3))
    with pytest.raises(InputError, match=r"arm\.H must be > .* every link energy stays positive"):
        ChainParams(links=links(3), H=chain.h_min)
    ChainParams(links=links(3), H=chain.h_min + 100 * sum(lengths))
    with pytest.raises(InputError, match=r"arm\.H must be in"):
        ChainParams(links=links(3), H=chain.h_min + 100 * sum(lengths) * 1.001)
    with pytest.raises(InputError, match=r"arm\.g must be in \[0\.01, 250\]"):
        ChainParams(links=links(3), g=0.0)


def test_two_links_have_the_ranges_of_the_two_link_arm():
    """H accepted by one exactly when by the other (the bound max(lc1, l1 + lc2) and span)."""
    arm = ArmParams()
    for H in np.linspace(0.0, 200.0, 2001):
        try:
            ArmParams(H=float(H))
            ok = True
        except InputError:
            ok = False
        try:
            ChainParams.from_vector(np.r_[arm.to_vector()[:8], H, arm.g])
            assert ok, H
        except InputError:
            assert not ok, H


def test_vector_layout_and_round_trips():
    arm = ArmParams(m1=2.0, m2=3.0, I1=0.5, I2=0.25, l1=0.9, l2=0.6, lc1=0.4, lc2=0.3, H=2.0,
                    g=9.0)
    chain = ChainParams.from_arm(arm)
    assert np.array_equal(chain.to_vector(), arm.to_vector())
    assert chain.param_names == PARAM_NAMES == chain_param_names(2)
    assert chain.to_arm() == arm and chain.n_links == 2
    c4 = ChainParams(links=links(4), H=3.0, g=5.0)
    p = c4.to_vector()
    assert p.shape == (18,)
    assert list(p[:4]) == [k.m for k in c4.links] and list(p[4:8]) == [k.I for k in c4.links]
    assert list(p[8:12]) == [k.l for k in c4.links]
    assert list(p[12:16]) == [k.lc for k in c4.links]
    assert list(p[16:]) == [3.0, 5.0]
    assert c4.param_names[:5] == ("m1", "m2", "m3", "m4", "I1")
    assert c4.param_names[-4:] == ("lc3", "lc4", "H", "g")
    assert ChainParams.from_vector(p) == c4
    assert ChainParams(**{**c4.to_dict()}) == c4
    with pytest.raises(InputError, match="4 n \\+ 2 entries"):
        ChainParams.from_vector(np.ones(11))
    with pytest.raises(InputError, match="not a two-link arm"):
        c4.to_arm()
    assert LinkParams.from_mapping(LINK) == LinkParams(**LINK)
    with pytest.raises(InputError, match=r"link\.lc must be in \(0, l\]"):
        LinkParams(m=1.0, I=1.0, l=0.5, lc=0.6)


# --------------------------------------------------------------------------- [arm]


def test_links_of_two_are_the_two_link_arm():
    keys = {"m1": 2.0, "m2": 1.5, "I1": 0.06, "I2": 0.03125, "l1": 0.6, "l2": 0.5,
            "lc1": 0.3, "lc2": 0.25, "H": 1.4, "g": 9.0}
    table = {"links": [{"m": 2.0, "I": 0.06, "l": 0.6, "lc": 0.3},
                       {"m": 1.5, "I": 0.03125, "l": 0.5, "lc": 0.25}], "H": 1.4, "g": 9.0}
    assert Config.from_dict({"arm": table}).arm == Config.from_dict({"arm": keys}).arm
    assert type(build_arm(table)) is ArmParams
    cfg = Config(arm=ChainParams(links=table["links"]))
    assert type(cfg.arm) is ArmParams and cfg.n_links == 2
    assert Config().n_links == 2


@pytest.mark.parametrize("n", [3, 4, 6])
def test_chain_config_round_trips(n, tmp_path):
    cfg = Config.from_dict({"arm": {"links": links(n), "g": 3.7}})
    assert isinstance(cfg.arm, ChainParams) and cfg.n_links == n and cfg.arm.g == 3.7
    assert Config.from_dict(cfg.to_dict()) == cfg
    assert Config(arm={"links": links(n)}).n_links == n
    toml = tmp_path / "c.toml"
    rows = ",\n".join("{ " + ", ".join(f"{k} = {x!r}" for k, x in link.items()) + " }"
                      for link in links(n))
    toml.write_text(f"[arm]\nlinks = [\n{rows}\n]\nH = 5.0\n")
    assert load_config(toml).arm == ChainParams(links=links(n), H=5.0)


def test_shipped_toml_twin_loads():
    from pathlib import Path

    cfg = load_config(Path(__file__).resolve().parent.parent / "examples" / "three_link.toml")
    assert cfg.n_links == 3 and cfg.arm.links[1] == LinkParams(1.5, 0.03125, 0.5, 0.25)


@pytest.mark.parametrize("table, match", [
    ({"m1": 1.0, "links": links(3)}, r"two-link keys \(m1\) cannot be given with links"),
    ({"lc2": 0.1, "urdf": "x.urdf", "joints": ["a", "b"]},
     r"two-link keys \(lc2\) cannot be given with urdf"),
    ({"links": links(3), "urdf": "x.urdf"}, "give links or urdf, not both"),
    ({"joints": ["a", "b"]}, "joints belong to urdf"),
    ({"tip": "tool", "links": links(3)}, "tip belong to urdf"),
    ({"urdf": "x.urdf"}, "urdf needs joints"),
    ({"urdf": 3, "joints": ["a", "b"]}, "arm.urdf must be the path"),
    ({"urdf": "x.urdf", "joints": "a"}, "arm.joints must be a list"),
    ({"link": links(3)}, r"unknown key\(s\) in \[arm\]: link; .*did you mean 'links'\?"),
    ({"links": {"m": 1}}, "arm.links must be a list"),
    ({"links": links(3), "H": 0.1}, r"arm\.H must be >"),
])
def test_arm_table_errors(table, match):
    with pytest.raises(InputError, match=match):
        Config.from_dict({"arm": table})


def test_updated_arm():
    chain = Config(arm={"links": links(3)})
    assert chain.updated(arm={"H": 9.0}).arm == ChainParams(links=links(3), H=9.0)
    assert chain.updated(arm={"links": links(4)}).n_links == 4
    two = chain.updated(arm={"links": links(2)})
    assert type(two.arm) is ArmParams
    assert Config().updated(arm={"links": links(5)}).n_links == 5
    assert Config().updated(arm={"m2": 2.0}).arm == ArmParams(m2=2.0)  # as before
    with pytest.raises(InputError, match="two-link keys"):
        chain.updated(arm={"m1": 2.0})


# --------------------------------------------------------------------------- guards

MESSAGE = r"arm: a chain of 3 links is not supported by {} yet \(two links only\)"


@pytest.fixture(scope="module")
def chain3():
    return Config(arm={"links": links(3)})


def test_require_two_links(chain3):
    require_two_links(Config(), "x")
    require_two_links(None, "x")
    require_two_links(ArmParams(), "x")
    with pytest.raises(InputError, match=MESSAGE.format("ecd-opt solve")):
        require_two_links(chain3, "ecd-opt solve")
    assert two_link_arm(ChainParams.from_arm(ArmParams()), "x") == ArmParams()
    assert two_link_arm(None, "x") == ArmParams()


def test_every_two_link_entry_point_refuses_a_chain(chain3):
    """``run_job`` and ``EfficiencyProblem.build`` take chains (tests/test_chain_solve.py),
    and so does ``run_sweep`` (tests/test_chain_sweep.py)."""
    from ecd_opt.classify.pipeline import classify_phi12
    from ecd_opt.gamma import solve_gamma
    from ecd_opt.variation.static_point import analyse_static_point
    from ecd_opt.witness import gamma12_witness

    calls = {
        "solve_gamma": lambda: solve_gamma(chain3),
        "classify_phi12": lambda: classify_phi12(chain3),
        "analyse_static_point": lambda: analyse_static_point(None, chain3.arm),
        "gamma12_witness": lambda: gamma12_witness(chain3.arm),
    }
    for where, call in calls.items():
        with pytest.raises(InputError, match=MESSAGE.format(where)):
            call()


def test_gamma_problem_solve_refuses_a_chain(chain3):
    from ecd_opt.gamma import GammaProblem

    problem = GammaProblem.build(harmonics=2, points=9)  # the arm enters at solve
    with pytest.raises(InputError, match=MESSAGE.format("GammaProblem.solve")):
        problem.solve(chain3.arm)


@pytest.mark.parametrize("command", ["reproduce"])
def test_every_command_refuses_a_chain_with_exit_2(command, tmp_path, capsys):
    """Every command but ``evaluate`` (tests/test_chain_figures.py), ``gamma``,
    ``variation``, ``classify``, ``solve`` and ``sweep`` (tests/test_chain_gamma.py,
    test_chain_variation.py, test_chain_classify.py, test_chain_solve.py,
    test_chain_sweep.py) refuses."""
    from ecd_opt.cli.main import main

    rows = ", ".join("{ " + ", ".join(f"{k} = {x!r}" for k, x in link.items()) + " }"
                     for link in links(3))
    toml = tmp_path / "c.toml"
    toml.write_text(f"[arm]\nlinks = [{rows}]\n")
    args = [command, "--config", str(toml)]
    if command in ("solve", "reproduce", "sweep"):
        args += ["--out", str(tmp_path / "out")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert f"ecd-opt {command}: error: arm: a chain of 3 links is not supported by " \
           f"ecd-opt {command} yet (two links only)" in err
    assert not (tmp_path / "out").exists()
