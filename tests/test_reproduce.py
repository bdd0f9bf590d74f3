"""``ecd-opt reproduce``: every published number of the paper against ours.

References: the paper (Fathizadeh & Richter, arXiv 2410.21185) prints
``P = [[0.051, 0.040], [0.040, 0.033]]`` and ``Q = [[0.298, 0.076],
[0.076, 0.076]]`` at ``q = (-pi/2, 0)`` (three decimals; its ``P12 = 0.040``
is a rounding slip of ``1.2625 / (2 * 16.0884) = 0.0392``), and the static
extremum whose energy ratio is ``gamma_21 = E1 / E2 = 1.64 / 0.75``.
"""

from __future__ import annotations

import json

import pytest

from ecd_opt.cli.main import main
from ecd_opt.reproduce import REPRODUCTION_FIGURES

PRINTED_DECIMALS = 3  # the paper's P and Q
GAMMA_21 = 1.64 / 0.75


def _reproduce(out, *extra):
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["-q", "reproduce", "--samples", "20000", "--starts", "1", "--out", str(out),
                   "--json", *extra])
    return rc, json.loads(buf.getvalue()), out


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    """The paper's section (the three-link one is the long suite's)."""
    return _reproduce(tmp_path_factory.mktemp("repro"), "--no-chain")


@pytest.fixture(scope="module")
def reproduced_chain(tmp_path_factory):
    return _reproduce(tmp_path_factory.mktemp("repro-chain"))


def test_exit_and_every_row_filled(reproduced):
    rc, doc, _ = reproduced
    assert rc == 0
    rows = doc["rows"]
    assert len(rows) >= 20
    for r in rows:
        assert set(r) >= {"quantity", "paper", "ours", "abs_diff", "note"}
        assert r["ours"] not in (None, ""), r["quantity"]
        if isinstance(r["paper"], (int, float)) and isinstance(r["ours"], (int, float)):
            assert r["abs_diff"] == pytest.approx(abs(r["ours"] - r["paper"]), abs=1e-15)
        if r["paper"] is None:  # the paper gives no value: say so
            assert r["note"]


def test_gamma_P_Q_agree_to_printed_digits(reproduced):
    rows = {r["quantity"]: r for r in reproduced[1]["rows"]}
    g = rows["gamma_21 = sup avg(E1)/avg(E2)"]
    assert g["ours"] == pytest.approx(GAMMA_21, rel=1e-6) and g["note"] == ""
    for name in ("P11", "P22", "Q11", "Q12", "Q22"):
        r = rows[f"{name} at (-pi/2, 0)"]
        assert round(r["ours"], PRINTED_DECIMALS) == r["paper"], name
        assert r["note"] == ""
    p12 = rows["P12 at (-pi/2, 0)"]
    assert round(p12["ours"], 4) == 0.0392 and p12["paper"] == 0.040
    assert "rounding slip" in p12["note"]
    assert rows["conjugate point of t = 0 (Jacobi test)"]["ours"].startswith("none")
    assert "sinh" in rows["conjugate point of t = 0 (Jacobi test)"]["note"]


def test_markdown_and_figures_written(reproduced):
    _, doc, out = reproduced
    text = (out / "reproduction.md").read_text()
    assert "| P12 at (-pi/2, 0) | 0.04 |" in text
    import re

    head = text.split("## Beyond the paper")[0].split("\n\n## ")[0]
    rows = [ln for ln in head.splitlines() if ln.startswith("| ")]
    assert len(rows) >= 20
    for ln in rows:  # six cells each: a bar inside a cell is escaped
        assert len(re.findall(r"(?<!\\)\|", ln)) == 7, ln
    assert "## Beyond the paper" in text and len(doc["beyond"]) == 4
    for name in REPRODUCTION_FIGURES:
        assert (out / name).stat().st_size > 1000, name
        assert f"]({name})" in text


@pytest.mark.slow  # the chain's gamma table: about 20 s
def test_chain_section(reproduced_chain):
    """The three-link section: gamma_21 of the chain is the static 2.5555... =
    m1 (H - lc1) / (m2 (H - l1 - lc2)) (docs/gamma_and_variation.md), every other ratio
    unbounded; the sign vector classified on the run's samples (at most 200,000)."""
    rc, doc, out = reproduced_chain
    assert rc == 0
    ch = doc["chain"]
    assert ch["n_links"] == 3 and ch["success"]
    rows = {r["label"]: r for r in ch["gamma"]}
    assert rows["gamma_21"]["finite"] and rows["gamma_21"]["sup"] == pytest.approx(
        2.0 * (1.45 - 0.3) / (1.5 * (1.45 - 0.6 - 0.25)), rel=1e-8)
    assert not any(rows[k]["finite"] for k in ("gamma_12", "gamma_32", "gamma_23"))
    var = {v["interface"]: v for v in ch["variation"]}
    assert var[1]["verdict"] == "weak minimum" and var[1]["conjugate_point"] is None
    assert var[2]["verdict"] == "neither"
    cls = ch["classification"]
    assert cls["samples"] == 20000 and [x["interface"] for x in cls["interfaces"]] == [1, 2]
    assert cls["joint"][0]["classes"] == ["++", "+-", "-+", "--"]
    text = (out / "reproduction.md").read_text()
    head, _ = text.split("## Beyond the paper")
    assert "## A three-link chain (beyond the paper)" in head  # printed by the CLI too
    assert "| gamma_21 | E1/E2 | 2.55555556 | finite |" in head
    assert "sign-vector accuracy" in head
    # the efficiency optimum of the chain: verified, the ECD classes respected (phi_min = 0 on
    # both interfaces), never better than the optimum without ECD beyond the tolerance
    eff = ch["efficiency"]
    a, b = eff["with_ecd"], eff["without_ecd"]
    assert a["success"] and b["success"]
    assert all(x >= -1e-6 for x in a["phi_avg"]) and set(a["classes"]) <= {"+", "0"}
    assert a["eta"] <= b["eta"] * (1 + 2e-3)
    assert "### Efficiency optimum" in head and "| with ECD |" in head


def test_chain_config_is_the_shipped_arm():
    from pathlib import Path

    from ecd_opt.config.core import load_config
    from ecd_opt.reproduce_chain import three_link_config

    shipped = Path(__file__).resolve().parent.parent / "examples" / "three_link.toml"
    cfg = three_link_config()
    assert cfg.arm == load_config(shipped).arm and cfg.n_links == 3
    assert cfg.task.joint_endpoints(cfg.arm)[0].shape == (3,)
