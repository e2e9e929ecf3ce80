"""Pages tested like code: the README and every page under docs/.

- Every ```python block of a page runs, in order, in one namespace, in a
  temporary folder (with the repository's `examples/` reachable as
  `examples/`). A ```text block right after a python block is the output it
  must print: exactly, except that a line `...` stands for any lines (none
  included) and `...` inside a line for any characters of that line.
- Every command of a ```bash block runs (from the same kind of folder, and
  must exit 0) unless `SKIP` names it with the reason; a ```text block after
  a bash block is compared with what its commands print, as above.
- Every ```toml block is a scene: it is loaded with `dahm.load_scene` and,
  when it has a target, solved.
- Every page is covered: run here, or named in `ELSEWHERE` with the test
  that runs it, or without code blocks.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

import dahm

ROOT = Path(__file__).resolve().parent.parent

# The pages whose blocks run here.
PAGES = [
    "README.md",
    "docs/index.md",
    "docs/howto/solve-one.md",
    "docs/howto/own-manipulator.md",
    "docs/howto/obstacles.md",
    "docs/howto/many-problems.md",
    "docs/howto/reproduce-paper.md",
    "docs/howto/plan.md",
    "docs/api/errors.md",
    "docs/api/options.md",
]

# Pages whose python blocks another test runs (their bash blocks run here).
ELSEWHERE = {
    "docs/howto/view.md": "tests/test_view.py::test_the_howto_snippets_run",
    "docs/howto/compare-designs.md": "tests/test_view.py::test_the_howto_snippets_run",
}

# Code run before a page's first block, and why.
PRELUDE = {
    # The API pages show a call on a problem that the page does not build.
    "docs/api/errors.md": "import dahm\n",
    "docs/api/options.md": (
        "import dataclasses\nimport dahm\n"
        "m = dahm.Manipulator.vgt(20)\nobstacles = dahm.ObstacleGrid.s_field()\n"
        "target = dahm.real_targets(m, obstacles, 1, seed=1)[0][0]\n"
    ),
}

# Text replaced in a page's blocks before they run, and why.
SUBSTITUTE = {
    # The pages connect to a scheduler by its address; the test starts one here.
    'Client("tcp://scheduler-host:8786")': (
        "Client(__import__('distributed').LocalCluster(n_workers=1, threads_per_worker=1, processes=False))"
    ),
}

# Commands of bash blocks that do not run here, each with the reason.
SKIP = {
    "pip install .": "installs the package: the tests run on the installed package",
    "pip install '.[test]'": "installs the package: the tests run on the installed package",
    "pip install '.[bench]'": "installs extras: the test extra already holds them",
    "pip install 'dahm[view]'": "installs extras: the test extra already holds them",
    "pytest -q": "the test suite itself",
    "cargo test": "the Rust tests: .ci/run runs them",
    "dahm bench --quick": "about 3.5 min on 2 cores (every part); .ci/run runs it on the installed wheel",
    "dahm bench": "the full run, about an hour; benches/*-results.md record one",
}

# ```text blocks that are not the output of the block before them, by page and the start
# of their first line, and what they are. Every other text block is compared.
NOT_OUTPUT = {
    ("README.md", "Cargo.toml"): "the layout of the repository",
}

FENCE = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```[ \t]*$", re.S | re.M)


def fences(text: str) -> list[tuple[str, str, str | None]]:
    """The code blocks of a page: (language, body, the text block right after or None)."""
    found = [(m.group(1), m.group(2), m.start(), m.end()) for m in FENCE.finditer(text)]
    out = []
    k = 0
    while k < len(found):
        lang, body, _, end = found[k]
        shown = None
        if lang in ("python", "bash") and k + 1 < len(found):
            nlang, nbody, nstart, _ = found[k + 1]
            if nlang == "text" and text[end:nstart].strip() == "":
                shown = nbody
                k += 1
        out.append((lang, body, shown))
        k += 1
    return out


def matches(printed: str, shown: str) -> bool:
    """Whether the printed text is the shown one, `...` as described above."""
    parts = []
    for line in shown.splitlines(keepends=True):
        if line.strip() == "...":
            parts.append(r"(?:[^\n]*\n)*?")
        else:
            parts.append("[^\n]*?".join(re.escape(p) for p in line.split("...")))
    return re.fullmatch("".join(parts), printed) is not None


def commands(body: str) -> list[str]:
    """The commands of a bash block: its lines without comments, split at `&&`."""
    out = []
    for line in body.splitlines():
        line = re.sub(r"(^|\s)#.*$", "", line).strip()
        out += [c.strip() for c in line.split("&&") if c.strip()]
    return out


def page_text(page: str) -> str:
    return (ROOT / page).read_text(encoding="utf-8")


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A temporary working folder with the repository's examples reachable."""
    (tmp_path / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("page", PAGES)
def test_the_python_blocks_run_and_print_what_the_page_shows(page, folder):
    blocks = [(body, shown) for lang, body, shown in fences(page_text(page)) if lang == "python"]
    assert blocks, f"{page} has no python block"
    namespace: dict = {"__name__": "__page__"}
    if page in PRELUDE:
        exec(compile(PRELUDE[page], f"{page}, prelude", "exec"), namespace)
    for k, (code, shown) in enumerate(blocks, 1):
        for old, new in SUBSTITUTE.items():
            code = code.replace(old, new)
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code, f"{page}, python block {k}", "exec"), namespace)
        if shown is not None:
            assert matches(out.getvalue(), shown), f"{page}, python block {k} printed:\n{out.getvalue()}"
    client = namespace.get("client")
    if client is not None:
        cluster = client.cluster
        client.close()
        if cluster is not None:
            cluster.close()


def bash_blocks():
    for page in PAGES + list(ELSEWHERE):
        for k, (_lang, body, shown) in enumerate(
            [f for f in fences(page_text(page)) if f[0] == "bash"],
            1,
        ):
            yield pytest.param(page, body, shown, id=f"{page}-bash{k}")


@pytest.mark.parametrize(("page", "body", "shown"), list(bash_blocks()))
def test_the_bash_blocks_run(page, body, shown, folder):
    printed = []
    ran = skipped = 0
    for cmd in commands(body):
        if cmd in SKIP:
            skipped += 1
            continue
        argv = shlex.split(cmd)
        if argv[0] == "dahm":
            argv = [sys.executable, "-m", "dahm", *argv[1:]]
        elif argv[0] == "python":
            argv[0] = sys.executable
        run = subprocess.run(argv, capture_output=True, text=True, timeout=300, env={**os.environ, "MPLBACKEND": "Agg"})
        assert run.returncode == 0, f"{page}: `{cmd}` exited {run.returncode}:\n{run.stderr[-3000:]}"
        printed.append(run.stdout)
        ran += 1
    if shown is not None:
        assert matches("".join(printed), shown), f"{page}: the block printed:\n{''.join(printed)}"
    if not ran:
        pytest.skip(f"{page}: every command is in SKIP ({skipped})")


def test_every_skipped_command_is_on_a_page():
    on_pages = {
        c
        for page in PAGES + list(ELSEWHERE)
        for lang, body, _ in fences(page_text(page))
        if lang == "bash"
        for c in commands(body)
    }
    stale = sorted(c for c in SKIP if c not in on_pages)
    assert not stale, f"SKIP names commands no page has: {stale}"


def toml_blocks(page: str) -> list[str]:
    return [body for lang, body, _ in fences(page_text(page)) if lang == "toml"]


@pytest.mark.parametrize("page", [p for p in PAGES + list(ELSEWHERE) if toml_blocks(p)])
def test_the_scenes_load(page, folder):
    scenes = toml_blocks(page)
    for k, body in enumerate(scenes, 1):
        path = folder / f"scene{k}.toml"
        path.write_text(body, encoding="utf-8")
        scene = dahm.load_scene(path)
        if scene.target is not None:
            scene.solve()


def all_pages() -> list[str]:
    return ["README.md"] + sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md"))


@pytest.mark.parametrize("page", all_pages())
def test_every_page_with_code_is_run(page):
    langs = [lang for lang, _, _ in fences(page_text(page))]
    if page in PAGES:
        return
    if page in ELSEWHERE:
        shown = [s for lang, _, s in fences(page_text(page)) if lang == "python" and s is not None]
        assert not shown, f"{page} shows output that {ELSEWHERE[page]} does not compare"
        return
    code = [lang for lang in langs if lang in ("python", "bash", "toml", "sh", "console", "")]
    assert not code, f"{page} has code blocks ({code}) but is not in PAGES"


@pytest.mark.parametrize("page", PAGES + list(ELSEWHERE))
def test_every_block_has_a_known_language(page):
    for lang, _, _ in fences(page_text(page)):
        assert lang in ("python", "bash", "toml", "text"), f"{page}: a ```{lang} block is neither run nor shown output"


@pytest.mark.parametrize("page", PAGES + list(ELSEWHERE))
def test_every_text_block_is_compared(page):
    """A text block that does not follow a python or bash block directly would not be compared."""
    for lang, body, _ in fences(page_text(page)):
        if lang == "text":  # not taken as the output of the block before it
            named = [key for key in NOT_OUTPUT if key[0] == page and body.startswith(key[1])]
            assert named, f"{page}: a text block ({body[:40]!r}) does not follow a python or bash block directly"


def test_the_matcher():
    assert matches("a 1 b\nc\n", "a ... b\nc\n")
    assert matches("x\ny\nz\nw\n", "x\n...\nw\n")
    assert matches("x\nw\n", "x\n...\nw\n")
    assert not matches("a 1 b\nc\nd\n", "a ... b\nc\n")
    assert not matches("a\n1 b\n", "a ... b\n")


def test_the_home_page_links_every_howto():
    home = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    for page in sorted((ROOT / "docs" / "howto").glob("*.md")):
        assert f"(howto/{page.name})" in home, page.name


def test_the_api_index_gives_the_real_signatures():
    """A call on the API index (`dahm.f(a, b=1, *, c=...)`) names real parameters, in their
    order, with their defaults where it gives one (`...` for a default or for the rest); the
    calls written out in full (`FULL`) name every parameter."""
    import dataclasses
    import inspect

    full = {"solve", "solve_batch", "real_targets", "evaluate", "distance"}
    text = page_text("docs/api/index.md")
    seen = set()
    for name, args in re.findall(r"^\| `dahm\.(\w+)\((.*?)\)`", text, re.M):
        if args in ("", "..."):
            continue
        params = list(inspect.signature(getattr(dahm, name)).parameters.values())
        names = [p.name for p in params]
        shown = []
        for part in (a.strip() for a in args.split(",")):
            if part in ("*", "..."):
                continue
            key, _, default = part.partition("=")
            key = key.lstrip("*")
            assert key in names, f"dahm.{name} has no parameter {key}: {names}"
            p = params[names.index(key)]
            if default and default != "...":
                assert eval(default) == p.default, f"dahm.{name}({key}=): the default is {p.default!r}"
            shown.append(key)
        assert shown == sorted(shown, key=names.index), f"dahm.{name}: the order is {names}"
        if name in full:
            assert shown == names, f"dahm.{name}: {names}"
        seen.add(name)
    assert full <= seen
    n = int(re.search(r"the (\d+) options of `solve`", text).group(1))
    assert n == len(dataclasses.fields(dahm.Options))
