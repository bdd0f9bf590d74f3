"""A Ctrl-C that a CasADi call swallows still ends the run with exit 130 and no folder."""

from __future__ import annotations

import signal

import pytest

from ecd_opt import _interrupt
from ecd_opt.cli.main import main


def _swallowed_sigint() -> None:
    """A SIGINT whose KeyboardInterrupt is caught, as CasADi may do inside a call."""
    try:
        signal.raise_signal(signal.SIGINT)
    except KeyboardInterrupt:
        pass


def test_swallowed_interrupt_is_raised_at_the_next_checkpoint():
    with _interrupt.watching():
        _interrupt.check()  # nothing yet
        _swallowed_sigint()
        assert _interrupt.requested()
        with pytest.raises(KeyboardInterrupt):
            _interrupt.check()
    assert not _interrupt.requested()  # cleared when the block ends
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.parametrize("disguise", [None, SystemError, RuntimeError])
def test_cli_exits_130_and_writes_nothing(tmp_path, monkeypatch, capsys, disguise):
    """Swallowed (the run goes on to the end) or turned into another exception: exit 130,
    one line, and the result folder is not committed."""
    import ecd_opt.cli._solve as solve_cmd

    class Done:
        success = True

        def summary(self) -> str:
            return "done"

    def fake_job(*args, **kwargs):
        _swallowed_sigint()
        if disguise is not None:
            raise disguise("<function DM.__array__> returned a result with an exception set")
        return Done()

    monkeypatch.setattr(solve_cmd, "run_job", fake_job)
    monkeypatch.setattr(solve_cmd, "write_job_outputs", lambda *a, **k: [])
    monkeypatch.setattr(solve_cmd.EfficiencyProblem, "build",
                        staticmethod(lambda config, model=None: None))
    assert main(["solve", "--out", str(tmp_path / "D"), "--no-plots"]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["ecd-opt solve: interrupted"]
    assert list(tmp_path.iterdir()) == []
