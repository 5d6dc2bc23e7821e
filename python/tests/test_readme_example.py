"""The README's Python example ("From Python"), run on the quick run."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_example_runs(core, quick_run, capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert len(blocks) == 1
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 10
    assert '"out/quick"' in code
    exec(compile(code.replace('"out/quick"', repr(str(quick_run))), "README.md", "exec"), {})
    printed = capsys.readouterr().out
    assert "vortices, the largest of" in printed
