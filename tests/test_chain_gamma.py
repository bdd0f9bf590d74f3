"""Tests of gamma per interface of a chain (:mod:`ecd_opt.chain_gamma`,
:mod:`ecd_opt.chain_witness`, :mod:`ecd_opt.pair_ratio`) and ``ecd-opt gamma`` on a chain.

References: the two-link ``gamma_21 = 1.64 / 0.75`` and :func:`ecd_opt.gamma.solve_gamma`
/ :func:`ecd_opt.witness.gamma12_witness` (two links through the chain path, to 1e-12);
10,000 random Fourier motions evaluated by the independent cycle averages
(:func:`ecd_opt.averages.build_cycle_averages` of :func:`ecd_opt.model.build_chain_model`);
closed forms: the spin witness's ``1/2 (m lc^2 + I) omega^2 + V`` over ``V``, the bend
witness's ``C / beta^2`` and the second-order motion ``beta^2 l_{i-1} l_i / (2 (l_{i-1} +
l_i))`` of joint ``i + 1``, the kinetic bound ``kappa`` against the generalised eigenvalues
of the hand-typed ``D_1``, ``D_2``; hand-typed chain energies (``tests/chain_hand.py``).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from chain_hand import energies, joint_positions
from references import GAMMA_21
from test_chain_model import random_chain

from ecd_opt._io import dumps
from ecd_opt.averages import build_cycle_averages
from ecd_opt.chain_gamma import kinetic_bound_21, kinetic_motion, solve_chain_gamma
from ecd_opt.chain_witness import (
    bend_motion,
    bend_witness,
    four_bar_motion,
    four_bar_witness,
    interface_witnesses,
    spin_witness,
)
from ecd_opt.cli.main import main
from ecd_opt.config.core import Config, load_config
from ecd_opt.config.drive import DriveParams
from ecd_opt.errors import InputError
from ecd_opt.gamma import solve_gamma
from ecd_opt.model import build_chain_model
from ecd_opt.pair_ratio import PairRatioProblem
from ecd_opt.params import ArmParams, ChainParams, LinkParams
from ecd_opt.witness import DEFAULT_SPIN_RATES as TWO_LINK_RATES
from ecd_opt.witness import gamma12_witness

EXACT = 1e-12             # closed forms and the two-link path
SAMPLES = 10_000          # random motions of the sup checks
EXAMPLE = "examples/three_link.toml"
SMALL = {"fourier": {"harmonics": 2}, "quadrature": {"points": 24}}

#: a chain whose kinetic bound beats its static sup (link 2 of tiny inertia)
KINETIC_CHAIN = ChainParams(links=[LinkParams(1.0, 0.5, 0.6, 0.3),
                                   LinkParams(1.0, 0.002, 0.5, 0.25),
                                   LinkParams(0.8, 0.01, 0.35, 0.15)])
FOUR = ChainParams(links=[LinkParams(2.0, 0.06, 0.6, 0.3), LinkParams(1.5, 0.03125, 0.5, 0.25),
                          LinkParams(0.8, 0.01, 0.35, 0.15), LinkParams(0.5, 0.005, 0.3, 0.12)])


def three_link_config() -> Config:
    return load_config(EXAMPLE).updated(**SMALL)


@pytest.fixture(scope="module")
def three():
    return solve_chain_gamma(three_link_config(), starts=2)


@pytest.fixture(scope="module")
def random_E():
    """``E_avg`` (3 x SAMPLES) of random motions of the example chain: mean angles uniform,
    harmonics of random scale (up to 4 rad), periods log-uniform in [0.2, 10] s."""
    cfg = three_link_config()
    avg = build_cycle_averages(build_chain_model(3), harmonics=2, points=24, symbolic="MX")
    rng = np.random.default_rng(11)
    nc = avg.basis.n_coeffs
    C = rng.uniform(-1, 1, (nc, SAMPLES)) * rng.uniform(0, 2, (1, SAMPLES)) ** 2
    C[[0, 5, 10]] = rng.uniform(-np.pi, np.pi, (3, SAMPLES))
    T = np.exp(rng.uniform(np.log(0.2), np.log(10.0), (1, SAMPLES)))
    out = avg.of_coefficients.map(SAMPLES, "thread", 2).call(
        {"c": C, "T": T, "F": np.zeros(2), "p": cfg.arm.to_vector(),
         "drive": DriveParams().for_joints(3).to_vector()})
    return np.asarray(out["E_avg"])


# ---- two links through the chain path -------------------------------------------------

def test_two_links_through_the_chain_path_give_todays_gamma_21(model):
    r = solve_chain_gamma(Config(), starts=3)
    today = solve_gamma(model=model, starts=3)
    row = r.row(1, 2)
    assert r.success and r.n_links == 2 and r.finite_labels == ["gamma_21"]
    assert row.finite and row.attained == "static" and row.label == "gamma_21"
    assert abs(row.sup - GAMMA_21) < EXACT and abs(row.sup - today.gamma_21) < EXACT
    assert abs(row.nlp.ratio - today.gamma_21) < EXACT and row.nlp.static
    np.testing.assert_allclose(row.posture, [-np.pi / 2, 0.0], atol=EXACT)
    assert f"{row.sup:.9g}" == "2.18666667"
    spin = r.row(2, 1)
    assert not spin.finite and spin.sup == np.inf and spin.consistent
    assert row.kinetic_bound == pytest.approx(kinetic_bound_21(ArmParams()), rel=EXACT)


def test_two_link_spin_witness_equals_gamma12_witness(model):
    new = spin_witness(ArmParams(), 1, TWO_LINK_RATES)
    old = gamma12_witness(ArmParams(), model=model)
    np.testing.assert_allclose(new.ratio, old.ratio, rtol=EXACT)
    np.testing.assert_allclose(new.E_num_avg, old.E2_avg, rtol=EXACT)


def test_two_link_cli_prints_todays_numbers(capsys):
    assert main(["gamma", "--starts", "3"]) == 0
    out = capsys.readouterr().out
    assert "gamma_21 (free)  2.18666667" in out and "gamma_12 witness" in out


# ---- the finite ratio gamma_21 -----------------------------------------------------------

def _generalised_bound(arm: ChainParams) -> float:
    """max over q2 of the largest eigenvalue of D_1 against D_2 (hand energies, polarised)."""
    n, best = arm.n_links, 0.0
    E2 = np.eye(n)[:2]
    for q2 in np.linspace(-np.pi, np.pi, 401):
        q = np.zeros(n)
        q[1] = q2

        def K(dq, q=q):
            return energies(q, dq, arm)[0][:2]

        D = np.empty((2, 2, 2))
        for a in range(2):
            for b in range(2):
                D[:, a, b] = K(E2[a] + E2[b]) - K(E2[a]) - K(E2[b])
        best = max(best, float(np.max(np.linalg.eigvals(np.linalg.solve(D[1], D[0])).real)))
    return best


def test_kinetic_bound_is_the_largest_generalised_eigenvalue():
    rng = np.random.default_rng(4)
    for arm in (random_chain(rng, 3), random_chain(rng, 4), KINETIC_CHAIN):
        assert kinetic_bound_21(arm) == pytest.approx(_generalised_bound(arm), rel=1e-10)


def test_gamma_21_is_the_static_sup_when_it_beats_the_kinetic_bound(three):
    arm = load_config(EXAMPLE).arm
    one, two = arm.links[:2]
    hanging = one.m * (arm.H - one.lc) / (two.m * (arm.H - one.l - two.lc))
    row = three.row(1, 2)
    assert row.attained == "static" and row.sup == pytest.approx(hanging, rel=EXACT)
    assert row.kinetic_bound < row.sup and row.nlp.static
    assert row.nlp.ratio == pytest.approx(hanging, rel=1e-9)


def test_gamma_21_is_the_kinetic_bound_when_it_beats_the_static_sup():
    cfg = Config.from_dict({"arm": KINETIC_CHAIN.to_dict(), **SMALL})
    r = solve_chain_gamma(cfg, starts=2, interfaces=[1])
    row = r.row(1, 2)
    kappa = kinetic_bound_21(KINETIC_CHAIN)
    assert r.success and row.attained == "fast motions" and row.sup == kappa
    assert row.static_sup < kappa and row.nlp.ratio <= kappa
    model = build_chain_model(3)
    ratios = []
    for amp in (0.03, 0.01, 0.003):  # omega = 1 / amp^2: the ratio climbs to kappa from below
        m = kinetic_motion(KINETIC_CHAIN, amp, omega=amp**-2)
        out = model.energies.map(64)(m.q, m.dq, KINETIC_CHAIN.to_vector())
        E = [float(np.mean(np.asarray(out[6 + j]))) for j in range(2)]
        ratios.append(E[0] / E[1])
    assert np.all(np.diff(ratios) > 0) and ratios[-1] <= kappa
    assert ratios[-1] > 0.98 * kappa


def test_finite_ratio_is_not_exceeded_by_random_motions_nor_witnesses(three, random_E):
    row = three.row(1, 2)
    assert float(np.max(random_E[0] / random_E[1])) <= row.sup * (1 + EXACT)
    for r in three.rows:
        for w in r.witnesses:
            assert np.all(w.E_avg[:, 0] / w.E_avg[:, 1] <= row.sup * (1 + EXACT))


# ---- the unbounded ratios ----------------------------------------------------------------

def test_unbounded_ratios_have_witnesses_beyond_100x_the_random_ones(three, random_E):
    assert three.success and three.finite_labels == ["gamma_21"]
    assert [r.label for r in three.rows] == ["gamma_21", "gamma_12", "gamma_32", "gamma_23"]
    for r in three.rows:
        if r.finite:
            continue
        a, b = r.numerator - 1, r.denominator - 1
        largest = float(np.max(random_E[a] / random_E[b]))
        best = max(float(np.max(w.ratio)) for w in r.witnesses)
        assert r.sup == np.inf and r.consistent and all(w.unbounded for w in r.witnesses)
        assert best > 100 * largest and best > r.nlp.ratio


def test_spin_witness_equals_its_closed_form():
    rng = np.random.default_rng(8)
    arm = random_chain(rng, 4)
    w_rates = np.array([0.5, 3.0, 40.0])
    for i in (1, 2, 3):
        w = spin_witness(arm, i, w_rates, points=48)
        link, p = arm.links[i], arm.links[i - 1]
        depth = sum(k.l for k in arm.links[:i - 1])
        V_i = p.m * arm.g * (arm.H - depth - p.lc)
        V_next = link.m * arm.g * (arm.H - depth - p.l)
        ref = (0.5 * (link.m * link.lc**2 + link.I) * w_rates**2 + V_next) / V_i
        np.testing.assert_allclose(w.ratio, ref, rtol=EXACT)
        np.testing.assert_allclose(w.K_avg[:, :i], 0.0, atol=0.0)
        assert w.unbounded
        assert w.constant == pytest.approx(0.5 * (link.m * link.lc**2 + link.I) / V_i, rel=EXACT)


def test_bend_moves_the_next_joint_at_second_order_and_tends_to_its_constant():
    rng = np.random.default_rng(9)
    arm = random_chain(rng, 4)
    for i in (2, 3):
        la, lb = arm.links[i - 2].l, arm.links[i - 1].l
        rest = np.array([0.0, -sum(k.l for k in arm.links[:i])])  # joint i + 1, straight
        for beta in (1e-2, 1e-3):
            m = bend_motion(arm, i, beta, omega=1.0, points=32)
            pts = np.array([joint_positions(m.q[:, k], arm)[i] for k in range(32)])
            shift = float(np.max(np.linalg.norm(pts - rest, axis=1)))
            assert shift == pytest.approx(beta**2 * la * lb / (2 * (la + lb)), rel=beta)
        # omega = 100 / beta^3: the kinetic energies dominate, the error is the O(beta^2)
        # of the geometry
        w = bend_witness(arm, i, (1e-2, 1e-3), omega_scale=100.0)
        err = np.abs(w.ratio * w.values**2 / w.constant - 1)
        assert np.all(err < 10 * w.values**2)


def test_four_bar_pins_its_joint_and_the_next_link_rests():
    for i, arm in ((3, FOUR), (4, random_chain(np.random.default_rng(3), 5))):
        m = four_bar_motion(arm, i, 7.0, crank=0.1, points=64)
        pin = np.array([joint_positions(m.q[:, k], arm)[i] for k in range(64)])
        assert np.max(np.abs(pin - pin[0])) < EXACT * 10
        # the rates are the time derivatives of the angles (spectral differentiation)
        wave = np.fft.fft(m.theta[i - 3:i] - m.theta[i - 3:i].mean(axis=1, keepdims=True))
        spectral = np.real(np.fft.ifft(1j * np.fft.fftfreq(64, 1 / 64) * wave))
        np.testing.assert_allclose(spectral * m.omega, m.dtheta[i - 3:i], atol=1e-9)
        w = four_bar_witness(arm, i)
        # K_{i+1} = 0 but for the round-off of the quadratic form dq^T D dq
        assert w.unbounded and np.all(w.K_avg[:, i] < 1e-12 * w.K_avg[:, i - 1])
        growth = (w.ratio[1:] - w.ratio[0]) / (w.omega[1:] ** 2 - w.omega[0] ** 2)
        np.testing.assert_allclose(growth, w.constant, rtol=1e-8)  # exactly omega^2


def test_interface_witnesses_pick_the_families():
    fam = [[w.family for w in interface_witnesses(FOUR, i, proximal_over_distal=True)]
           for i in (1, 2, 3)]
    assert fam == [[], ["bend"], ["four-bar", "bend"]]
    assert [w.family for w in interface_witnesses(FOUR, 3, proximal_over_distal=False)] == [
        "spin"]


@pytest.mark.slow
def test_four_links_table_has_the_four_bar_row():
    cfg = Config.from_dict({"arm": FOUR.to_dict(), **SMALL})
    r = solve_chain_gamma(cfg, starts=2, interfaces=[3])
    row = r.row(3, 4)
    assert r.success and not row.finite and row.witnesses[0].family == "four-bar"
    assert all(e.active_joints == 4 for e in r.extremals[0])


# ---- contract, input, CLI ------------------------------------------------------------------

def test_result_contract_and_summary(three):
    d = json.loads(dumps(three.to_dict()))
    assert d["finite_labels"] == ["gamma_21"] and len(d["table"]) == 4
    assert d["table"][1]["sup"] is None and d["table"][0]["attained"] == "static"
    assert len(d["static_extremals"]) == 2 and len(d["static_extremals"][1]) == 8
    text = three.summary()
    assert "finite, static at q = (-1.570796, 0.000000, *)" in text
    assert text.count("unbounded:") == 3 and "bend witness" in text
    assert len(repr(three).splitlines()) <= 10
    with pytest.raises(InputError, match="no row E1/E3"):
        three.row(1, 3)


@pytest.mark.parametrize(("call", "words"), [
    (lambda: PairRatioProblem.build(1, 3), "adjacent"),
    (lambda: PairRatioProblem.build(2, 3, harmonics=2, points=12).solve(ArmParams()),
     "needs 3 links"),
    (lambda: bend_witness(ArmParams()), "interface >= 2"),
    (lambda: four_bar_witness(load_config(EXAMPLE).arm), "interface >= 3"),
    (lambda: bend_witness(load_config(EXAMPLE).arm, 2, (2.0,)), r"bends\[0\]"),
    (lambda: spin_witness(ArmParams(), 1, (-1.0,)), r"omegas\[0\]"),
    (lambda: four_bar_witness(FOUR, 3, crank=1.0), "cannot close"),
    (lambda: solve_chain_gamma(three_link_config(), interfaces=[3]), r"interfaces\[0\]"),
])
def test_bad_input_is_a_clear_error(call, words):
    with pytest.raises(InputError, match=words):
        call()


def _toml(tmp_path):
    arm = load_config(EXAMPLE).arm
    rows = ", ".join("{ " + ", ".join(f"{k} = {x!r}" for k, x in link.to_dict().items()) + " }"
                     for link in arm.links)
    path = tmp_path / "three.toml"
    path.write_text(f"[arm]\nlinks = [{rows}]\n[fourier]\nharmonics = 2\n"
                    "[quadrature]\npoints = 24\n")
    return str(path)


def test_cli_gamma_on_a_chain_prints_the_table_and_json(tmp_path, capsys):
    cfg = _toml(tmp_path)
    assert main(["gamma", "--config", cfg, "--starts", "2", "--interface", "2"]) == 0
    text = capsys.readouterr().out
    assert "gamma_32" in text and "gamma_21" not in text and "unbounded" in text
    assert main(["gamma", "--config", cfg, "--starts", "2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["finite_labels"] == ["gamma_21"] and d["n_links"] == 3
    assert abs(d["table"][0]["sup"] - 2.5555555555555555) < EXACT


@pytest.mark.parametrize("extra", [["--task-constrained"], ["--plot", "x.png"],
                                   ["--interface", "3"]])
def test_cli_gamma_on_a_chain_bad_input_exits_2(tmp_path, capsys, extra):
    assert main(["gamma", "--config", _toml(tmp_path), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err


def test_cli_gamma_two_links_refuses_a_second_interface(capsys):
    assert main(["gamma", "--interface", "2"]) == 2
    assert "--interface" in capsys.readouterr().err
