"""The README's examples work: its TOML config loads, its Python snippets run."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ecd_opt import Config, load_config

README = (Path(__file__).resolve().parent.parent / "README.md").read_text()


def blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def test_quick_start_has_exactly_two_commands():
    quick = README.split("## Quick start", 1)[1].split("##", 1)[0]
    (cmds,) = re.findall(r"```bash\n(.*?)```", quick, flags=re.S)
    lines = [x for x in cmds.strip().splitlines() if x.strip()]
    assert lines == ['pip install -e ".[test]" && ecd-opt solve', "pytest"]


def test_readme_config_is_the_default(tmp_path):
    (toml,) = blocks("toml")
    p = tmp_path / "c.toml"
    p.write_text(toml)
    got, ref = load_config(p).to_dict(), Config().to_dict()
    assert got.keys() == ref.keys()
    for table in ref:  # the README writes lc1 = 0.16 where the default is 0.2 * 0.8
        assert got[table].keys() == ref[table].keys(), table
        for key, val in ref[table].items():
            if isinstance(val, float) or (isinstance(val, list) and val
                                          and isinstance(val[0], float)):
                assert got[table][key] == pytest.approx(val, rel=1e-15), (table, key)
            else:
                assert got[table][key] == val, (table, key)


def test_readme_python_snippets_run(capsys, tmp_path, monkeypatch):
    """Every ``python`` block of the README, in order, in one namespace (the docs' blocks:
    ``tests/test_docs_code.py``)."""
    monkeypatch.chdir(tmp_path)
    codes = blocks("python")
    assert codes
    namespace: dict[str, object] = {}
    for k, code in enumerate(codes):
        exec(compile(code, f"README.md block {k + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "eta" in out
    import matplotlib.pyplot as plt

    plt.close("all")
