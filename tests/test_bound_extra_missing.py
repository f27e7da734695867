"""`syntrack bound` without the optimal extra: one line, exit 2, nothing written."""

import sys

from syntrack.cli import main
from syntrack.optimal import EXTRA_MISSING


def test_bound_without_casadi_says_so_in_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "casadi", None)  # `import casadi` raises ImportError
    out = tmp_path / "out"
    assert main(["bound", "paper-eight", "--out", str(out)]) == 2
    assert capsys.readouterr().err == f"error: {EXTRA_MISSING}\n"
    assert EXTRA_MISSING == ("syntrack bound needs the optimal extra: pip install "
                             "'syntrack[optimal]'")
    assert not out.exists()
