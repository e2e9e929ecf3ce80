"""Pages tested like code: every python block of a page runs, in order, in
one namespace (in a temporary folder), and a ```text block right after a
python block is the output it must print."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# A python block, optionally followed by the text block of its output.
BLOCK = re.compile(r"^```python\n(.*?)^```\n(?:\n```text\n(.*?)^```\n)?", re.S | re.M)
PAGES = ["docs/howto/plan.md"]


@pytest.mark.parametrize("page", PAGES)
def test_the_snippets_run_and_print_what_the_page_shows(page, tmp_path, monkeypatch):
    text = (ROOT / page).read_text(encoding="utf-8")
    blocks = BLOCK.findall(text)
    assert blocks, f"{page} has no python block"
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for k, (code, shown) in enumerate(blocks, 1):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code, f"{page}, block {k}", "exec"), namespace)
        if shown:
            assert out.getvalue() == shown, f"{page}, block {k} printed:\n{out.getvalue()}"


def test_the_home_page_links_every_howto():
    home = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    for page in sorted((ROOT / "docs" / "howto").glob("*.md")):
        assert f"(howto/{page.name})" in home, page.name
