"""The README's five-line Python example runs (on the small study) and writes its figure."""

import os
import re

import pytest


def test_readme_example(source_dir, small_db, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    import matplotlib
    matplotlib.use("Agg")
    readme = (source_dir / "README.md").read_text()
    section = readme[readme.index("## Python"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(code.strip().splitlines()) == 5
    assert 'open("vdvp.db").export("surrogate"' in code
    code = code.replace('"vdvp.db"', repr(str(small_db))).replace('"surrogate"', '"tiny"')
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    png = tmp_path / "q_a.png"
    assert png.exists() and os.path.getsize(png) > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
