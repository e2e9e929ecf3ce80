"""The `dahm` command as a user meets it: help, version, errors, exit status, pipes."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import dahm
from conftest import BASIC_SCENE, MEETS_ITSELF, allow, write_scene
from dahm import _convert as cv
from dahm import _core, cli
from dahm.cli import main
from dahm.options import METHOD_OPTIONS, NAMES, NOT_FLAGGED, READ_BY_ALL, named_as


def run_dahm(*args: str, **kw: object) -> subprocess.CompletedProcess[str]:
    """`python -m dahm ...` in a child process (exit status and pipes are real)."""
    return subprocess.run([sys.executable, "-m", "dahm", *args], capture_output=True, text=True, timeout=300, **kw)


def table_rows(out: str) -> list[str]:
    """The step rows of `dahm solve`'s table (numbered "k- step ...")."""
    return [line for line in out.splitlines() if line.split("-", 1)[0].isdigit()]


# ----------------------------------------------------------------- version and help


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"dahm {dahm.__version__}"


def test_solve_help_states_units_statuses_and_methods(capsys):
    assert main(["solve", "--help"]) == 0
    out = capsys.readouterr().out
    assert "radians" in out and "manipulator's units" in out
    for status in dahm.solution.STATUSES:
        assert f"\n  {status} " in out
    for method in dahm.METHODS:  # --method choices come from the API
        assert method in out
    assert "h = n·L_max/(4N)" in out  # how the grid follows from the number of modules
    assert "exit status" in out


def test_method_choices_follow_dahm_methods(monkeypatch, capsys):
    monkeypatch.setattr(cli, "METHODS", (*dahm.METHODS, "future-method"))
    assert main(["solve", "--help"]) == 0
    assert "future-method" in capsys.readouterr().out


# ----------------------------------------------------------------- the step table


def default_problem():
    m = dahm.Manipulator.vgt(20)
    grid = dahm.ObstacleGrid.s_field()
    frames, _ = dahm.real_targets(m, grid, 1, 7)
    return m, frames[0], grid


def test_steps_2_prints_two_steps(capsys):
    total = len(dahm.solve(*default_problem(), seed=7).trace)
    assert main(["solve", "--steps", "2"]) == 0
    out = capsys.readouterr().out
    rows = table_rows(out)
    assert len(rows) == 2
    assert rows[0].startswith("1- inverse-kinematics")
    assert rows[1].startswith(f"{total}- first-collision (none)")
    (hidden,) = [line for line in out.splitlines() if line.startswith("...")]
    assert hidden.startswith(f"... {total - 2} steps not shown")


@pytest.mark.parametrize("limit", [0, 1, 3, 5, 8])
def test_steps_limit_is_the_number_of_rows(capsys, limit):
    total = len(dahm.solve(*default_problem(), seed=7).trace)
    assert total > 8
    assert main(["--steps", str(limit)]) == 0
    out = capsys.readouterr().out
    rows = table_rows(out)
    assert len(rows) == limit
    numbers = [int(r.split("-", 1)[0]) for r in rows]
    assert numbers == sorted(set(numbers))  # no step printed twice
    if limit >= 2:
        assert numbers[0] == 1 and numbers[-1] == total
    assert f"... {total - limit} steps not shown" in out


def test_all_steps_print_without_an_ellipsis(capsys):
    assert main(["--steps", "1000"]) == 0
    out = capsys.readouterr().out
    assert len(table_rows(out)) == len(dahm.solve(*default_problem(), seed=7).trace)
    assert "not shown" not in out


# ----------------------------------------------------------------- any number of modules


@pytest.mark.parametrize("manipulator", ["vgt", "rps"])
@pytest.mark.parametrize("field", ["p", "s"])
@pytest.mark.parametrize("modules", [1, 2, 5, 7, 12, 13, 33])
@allow(MEETS_ITSELF)
def test_any_number_of_modules_solves(capsys, manipulator, field, modules):
    code = main(["--manipulator", manipulator, "--field", field, "--modules", str(modules), "--steps", "0"])
    out = capsys.readouterr()
    assert code in (0, 1), out.err
    # Nothing on stderr but one-line warnings (a long chain may meet itself).
    assert all(line.startswith("dahm: warning: ") for line in out.err.splitlines()), out.err
    assert f"{modules}-module {manipulator.upper()}" in out.out
    assert "status " in out.out


@pytest.mark.parametrize("modules", [1, 5, 8, 10, 20, 33])
def test_field_size_keeps_the_paper_cell_size(modules):
    m = dahm.Manipulator.vgt(modules)
    n, h = cli.field_size(m)
    assert n % 20 == 0 and n >= 40 and n >= 4 * modules
    assert 2 * h / n == pytest.approx(2 * m.l_max / (4 * modules))  # the paper's cell: 4N cells over 2 L_max
    if modules == 20:
        assert (n, h) == (80, pytest.approx(1.5))


def test_divisions_are_checked(capsys):
    assert main(["--divisions", "31"]) == 2
    assert "--divisions must be an even number >= 32" in capsys.readouterr().err
    assert main(["--divisions", "40", "--modules", "10", "--steps", "0"]) in (0, 1)


# ----------------------------------------------------------------- user errors: one line, exit 2


@pytest.mark.parametrize(
    "argv, says",
    [
        (["--modules", "0"], f"--modules must be a positive integer at most {_core.MAX_MODULES}, got 0"),
        (["--modules", "five"], "--modules must be an integer, got 'five'"),
        (["--steps", "-1"], "--steps must be a non-negative integer, got -1"),
        (["--seed", str(2**64)], f"--seed must be a non-negative integer below 2**64, got {2**64}"),
        (["plan", "--parallel", "0"], "--parallel must be a positive integer, got 0"),
        (["--method", "nope"], "--method: invalid choice"),
        (["--target", "1", "2"], "--target takes 3 numbers"),
        (["--weight", "-1"], "--weight must be a finite number >= 0.0, got -1.0"),
        (["--weight", "inf"], "--weight must be a finite number >= 0.0, got inf"),
        (["--weight", "heavy"], "--weight must be a number, got 'heavy'"),
        (["--modules", "70000"], f"--modules must be a positive integer at most {_core.MAX_MODULES}, got 70000"),
        (
            ["info", "--modules", "70000"],
            f"dahm info: error: --modules must be a positive integer at most {_core.MAX_MODULES}, got 70000 "
            "(see dahm info --help)",
        ),
        (["--max-loops", str(2**63)], f"--max-loops must be a positive integer below 2**63, got {2**63}"),
        (["--cdn"], "--cdn goes with --html"),
        (["plan", "--cdn"], "--cdn goes with --html"),
        (["--bogus"], "unrecognized arguments: --bogus"),
        (["bench", "--parts", "nope"], "argument --parts: unknown part(s) nope"),
        (["bench", "--parts", ""], "argument --parts: no part given"),
        (["bench", "--parts", " , "], "argument --parts: no part given"),
        (["bench", "--parts", "table2,fig9,table2"], "argument --parts: table2 named more than once"),
    ],
)
def test_user_errors_are_one_line(capsys, argv, says):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert says in err
    assert len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("text", ["0", "10", "-3", str(2**70), "five", "1.5", ""])
def test_integer_flags_are_checked_by_the_library_with_its_message(text):
    # The flags' types re-implemented the library's range checks and their wording; now they call them.
    parse = cli._integer("--count", 1, 10)
    with pytest.raises(argparse.ArgumentError) as flag:
        parse(text)
    with pytest.raises(dahm.InvalidInputError) as library:
        cv.as_int(int(text) if text.lstrip("-").isdigit() else text, "--count", 1, 10)
    assert str(flag.value) == str(library.value)
    assert parse("9") == 9


@pytest.mark.parametrize("text", ["-0.5", "inf", "nan", "1e400", "heavy", "0x1"])
def test_number_flags_are_checked_by_the_library_with_its_message(text):
    parse = cli._number("--weight", 0.0)
    with pytest.raises(argparse.ArgumentError) as flag:
        parse(text)
    with pytest.raises(dahm.InvalidInputError) as library:
        try:
            value: float | str = float(text)
        except ValueError:
            value = text
        cv.as_float(value, "--weight", 0.0)
    assert str(flag.value) == str(library.value)
    assert parse("0.25") == 0.25


def test_plot_into_a_missing_folder_is_a_one_line_error(tmp_path, capsys):
    path = tmp_path / "no-such-folder" / "steps.png"
    assert main(["--plot", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.strip() == f"dahm solve: error: --plot: folder {str(path.parent)!r} does not exist"
    assert not path.parent.exists()


def test_plot_onto_a_folder_is_an_error(tmp_path, capsys):
    assert main(["--plot", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_plot_writes_the_file(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    path = tmp_path / "steps.png"
    assert main(["--plot", str(path), "--steps", "0", "--modules", "6"]) == 0
    assert f"wrote {path}" in capsys.readouterr().out
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_user_error_in_a_child_process_has_no_traceback(tmp_path):
    r = run_dahm("solve", "--plot", str(tmp_path / "missing" / "x.png"))
    assert r.returncode == 2
    assert r.stdout == ""
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


# ----------------------------------------------------------------- exit status and pipes


def test_exit_status_is_1_without_a_collision_free_answer(capsys):
    # The default problem needs seven passes of the loop: one pass ends at the loop limit, colliding.
    assert main(["--max-loops", "1"]) == 1
    assert "status loop-limit; UNACCEPTABLE" in capsys.readouterr().out


def test_exit_status_in_a_child_process():
    assert run_dahm("solve", "--steps", "0").returncode == 0
    r = run_dahm("solve", "--max-loops", "1", "--steps", "0")
    assert r.returncode == 1 and "UNACCEPTABLE" in r.stdout and r.stderr == ""


def test_a_closed_pipe_ends_quietly():
    # The reader is gone before dahm writes anything, as with `dahm solve | head -0`.
    proc = subprocess.Popen(
        [sys.executable, "-m", "dahm", "solve", "--steps", "1000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read()
    assert proc.wait(timeout=300) == 1
    assert err == ""


def test_piping_into_head_ends_quietly():
    r = subprocess.run(
        f"{sys.executable} -m dahm solve --steps 1000 | head -n 1",
        shell=True,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.stdout.startswith("dahm solve: 20-module VGT")
    assert r.stdout.count("\n") == 1
    assert "Error" not in r.stderr and "Traceback" not in r.stderr


# ----------------------------------------------------------------- dahm bench


def test_bench_writes_under_out(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    pytest.importorskip("tqdm")
    out = tmp_path / "results"
    argv = ["bench", "--quick", "--parts", "table2", "--targets", "1", "--out", str(out)]
    assert main(argv) == 0
    assert {p.name for p in out.iterdir()} >= {"summary.md", "table2.md", "raw.json"}
    assert "--out" in (out / "summary.md").read_text()


def test_bench_default_output_is_a_new_folder_in_the_working_directory(tmp_path, monkeypatch, capsys):
    pytest.importorskip("matplotlib")
    pytest.importorskip("tqdm")
    package = Path(dahm.__file__).parent
    before = set(package.rglob("*"))
    monkeypatch.chdir(tmp_path)
    assert main(["bench", "--quick", "--parts", "table2", "--targets", "1"]) == 0
    (made,) = tmp_path.iterdir()
    assert made.name.startswith("dahm-bench-") and (made / "summary.md").is_file()
    assert {p for p in package.rglob("*") if "__pycache__" not in p.parts} <= before


class Stream:
    """A stand-in for sys.stderr that is, or is not, a terminal."""

    def __init__(self, tty: bool):
        self.tty = tty

    def isatty(self) -> bool:
        return self.tty

    def write(self, text: str) -> int:
        return len(text)

    def flush(self) -> None:
        pass


@pytest.mark.parametrize("tty", [False, True])
def test_progress_bars_only_on_a_terminal(monkeypatch, tty):
    pytest.importorskip("tqdm")
    from dahm.bench.common import progress

    monkeypatch.setattr(sys, "stderr", Stream(tty))
    assert progress(range(3), "x").disable is (not tty)


# --------------------------------- the default problem and options
def test_cli_solves_the_default_problem(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "1- inverse-kinematics" in out and "first-collision" in out
    assert "status ok; collision-free" in out


def test_cli_options_and_errors(capsys, tmp_path):
    assert (
        main(
            [
                "solve",
                "--manipulator",
                "rps",
                "--modules",
                "6",
                "--field",
                "none",
                "--target",
                "0",
                "0",
                "0.3",
                "0",
                "0",
                "0",
            ]
        )
        == 0
    )
    assert "status ok" in capsys.readouterr().out
    assert main(["--target", "1", "2"]) == 2
    assert "--target takes 3 numbers" in capsys.readouterr().err
    assert main(["info", "--modules", "20"]) == 0
    out = capsys.readouterr().out
    assert "L_min = 1, L_max = 1.5" in out


# ----------------------------------------------------- scene files
def test_cli_solves_a_scene_and_plots_it(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    png = tmp_path / "out.png"
    assert main(["solve", str(write_scene(tmp_path, BASIC_SCENE)), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "collision exact" in out and "status" in out and png.stat().st_size > 5_000
    assert main([str(tmp_path / "missing.toml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["solve", str(write_scene(tmp_path, BASIC_SCENE.replace("n = 40", "n = 41"), "bad.toml"))]) == 2
    assert "obstacles" in capsys.readouterr().err


# ----------------------------------------------------- interactive pages (dahm.view)
NO_TARGET_SCENE = BASIC_SCENE.split("[target]")[0] + '[solver]\nmethod = "paper"\ncollision = "exact"\n'


def test_solve_html_writes_the_answer_with_its_loop(tmp_path, capsys):
    pytest.importorskip("plotly")
    page, small = tmp_path / "answer.html", tmp_path / "small.html"
    assert main(["solve", "--html", str(page)]) == 0
    out = capsys.readouterr().out
    assert f"wrote {page}" in out
    html = page.read_text()
    assert len(html) > 3_000_000 and "Plotly.addFrames" in html and "inverse-kinematics" in html  # the loop, embedded
    assert main(["solve", "--html", str(small), "--cdn"]) == 0
    assert small.stat().st_size < 1_000_000 and "cdn.plot.ly" in small.read_text()
    capsys.readouterr()
    assert main(["solve", "--html", str(tmp_path / "gone" / "a.html")]) == 2
    assert "--html: folder" in capsys.readouterr().err
    assert main(["solve", "--html", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_solve_a_scene_into_a_page(tmp_path, capsys):
    pytest.importorskip("plotly")
    page = tmp_path / "scene.html"
    assert main(["solve", str(write_scene(tmp_path, BASIC_SCENE)), "--html", str(page)]) == 0
    assert page.stat().st_size > 3_000_000 and "scene.toml" in page.read_text()


def test_view_draws_a_scene_and_its_answer(tmp_path, capsys):
    pytest.importorskip("plotly")
    page = tmp_path / "view.html"
    assert main(["view", str(write_scene(tmp_path, BASIC_SCENE)), "--html", str(page)]) == 0
    out = capsys.readouterr().out
    assert "method paper, collision exact" in out and "status" in out and f"wrote {page}" in out
    assert "exact test" in page.read_text() or "collides: no" in page.read_text()  # hover of the exact test


def test_a_scene_without_a_target_is_drawn_not_solved(tmp_path, capsys):
    pytest.importorskip("plotly")
    scene = write_scene(tmp_path, NO_TARGET_SCENE)
    assert dahm.load_scene(scene).target is None
    page = tmp_path / "bare.html"
    assert main(["view", str(scene), "--html", str(page)]) == 0
    assert "no target, configuration 0 shown" in capsys.readouterr().out
    assert page.stat().st_size > 3_000_000
    assert main(["solve", str(scene)]) == 2
    assert "no [target] table" in capsys.readouterr().err
    with pytest.raises(dahm.InvalidInputError, match="no \\[target\\]"):
        dahm.load_scene(scene).solve()


def test_view_needs_a_page_and_a_scene(tmp_path, capsys):
    assert main(["view", str(write_scene(tmp_path, BASIC_SCENE))]) == 2
    assert "--html" in capsys.readouterr().err
    assert main(["view", str(tmp_path / "missing.toml"), "--html", str(tmp_path / "a.html")]) == 2
    assert "does not exist" in capsys.readouterr().err


# ----------------------------------------------------------------- issue 20: the CLI's edges
WARNED_SCENE = """
[manipulator]
kind = "vgt"
modules = 20
[obstacles]
field = "s"
n = 40
half_size = 0.5
[target]
position = [1.0, 0.5]
"""


def test_a_warning_is_one_line_without_a_source_path(tmp_path):
    path = write_scene(tmp_path, WARNED_SCENE)
    r = run_dahm("solve", str(path))
    assert r.returncode in (0, 1)
    lines = r.stderr.splitlines()
    assert lines and all(line.startswith("dahm: warning: ") for line in lines), r.stderr
    assert ".py" not in r.stderr and "warnings.warn" not in r.stderr and "return solve(" not in r.stderr
    assert any("does not contain the manipulator's reach" in line for line in lines)


def test_warnings_are_one_line_only_for_the_run(tmp_path, capsys):
    import warnings

    before = warnings.showwarning
    path = write_scene(tmp_path, WARNED_SCENE)
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        main(["solve", str(path), "--steps", "0"])
    assert "dahm: warning: the obstacles' case space" in capsys.readouterr().err
    assert warnings.showwarning is before


def test_a_warning_made_an_error_is_one_line(tmp_path):
    path = write_scene(tmp_path, WARNED_SCENE)
    r = subprocess.run(
        [sys.executable, "-W", "error", "-m", "dahm", "solve", str(path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and r.stderr.startswith("dahm solve: error: ")
    assert "Traceback" not in r.stderr


def test_a_warning_is_written_above_a_progress_bar(monkeypatch, capsys):
    """With tqdm in use the warning goes through tqdm.write, which clears the
    bars and draws them again below it: no bar is left broken off."""
    written = []

    class FakeTqdm:
        @staticmethod
        def write(text, file=None):
            written.append(text)

    monkeypatch.setitem(sys.modules, "tqdm", type(sys)("tqdm"))
    sys.modules["tqdm"].tqdm = FakeTqdm
    cli._warning_line(dahm.DahmWarning("two\nlines"), dahm.DahmWarning, "x.py", 1)
    assert written == ["dahm: warning: two lines"]
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("command", ["solve", "plan", "view"])
def test_a_folder_or_a_non_utf8_file_as_a_scene_is_one_line_exit_2(tmp_path, command):
    (tmp_path / "folder.toml").mkdir()
    (tmp_path / "latin.toml").write_bytes(b'[manipulator]\nkind = "vgt"\n# caf\xe9\n')
    (tmp_path / "big.toml").write_text("# padding\n" * 200_000)
    for name, says in [("folder.toml", "is a folder"), ("latin.toml", "not UTF-8"), ("big.toml", "larger than")]:
        extra = ["--html", str(tmp_path / "out.html")] if command == "view" else []
        r = run_dahm(command, str(tmp_path / name), *extra)
        assert r.returncode == 2, (command, name, r.stderr)
        assert r.stderr.count("\n") == 1 and r.stderr.startswith(f"dahm {command}: error: ") and says in r.stderr, (
            r.stderr
        )
        assert "Traceback" not in r.stderr


@pytest.mark.parametrize("command", ["solve", "plan"])
def test_a_bad_scene_value_is_one_line_exit_2(tmp_path, capsys, command):
    path = write_scene(tmp_path, '[manipulator]\nkind = "vgt"\nmodules = 5\n[target]\nposition = [1e300, 0]\n')
    assert main([command, str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "target" in err and "1e9" in err


def test_large_counts_are_printed_exactly(capsys):
    assert main(["solve", "--method", "exhaustive", "--steps", "0"]) == 2
    err = capsys.readouterr().err
    assert "= 1152921504606846976" in err and "1152921504606847000" not in err
    assert main(["info", "--modules", "30"]) == 0
    # info writes counts as the viewer does (model.count_text): exact below 10^15, else three digits.
    assert f", {dahm.model.count_text(8**30)} configurations" in capsys.readouterr().out
    assert dahm.model.count_text(8**30) == "1.24e+27"


def test_solve_and_plan_take_the_default_problem_options_alike() -> None:
    # One function adds them to both commands (seeds, --plot and --html say what each makes).
    sub = next(a for a in cli.parser()._actions if isinstance(a, argparse._SubParsersAction))

    def options(command: str) -> dict[str, tuple[object, ...]]:
        return {
            a.dest: (a.option_strings, a.choices, a.help, getattr(a.type, "__qualname__", None), a.default)
            for a in sub.choices[command]._actions
            if a.dest in ("manipulator", "modules", "field", "divisions", "steps", "cdn")
        }

    assert len(options("solve")) == 6
    assert options("solve") == options("plan")


@pytest.mark.parametrize(
    ("command", "flags"),
    [
        ("solve", ["--method", "refine", "--modules", "3", "--seed", "99"]),
        ("solve", ["--target", "1", "0", "0", "--max-loops", "3", "--field", "p"]),
        ("plan", ["--parallel", "2", "--limit", "9", "--manipulator", "rps", "--divisions", "40"]),
    ],
)
def test_problem_options_with_a_scene_file_are_refused_not_dropped(tmp_path, capsys, command, flags):
    # They were silently ignored: `--method refine` with a scene printed the scene's paper answer.
    path = write_scene(tmp_path, BASIC_SCENE)
    assert main([command, str(path), *flags, "--steps", "1"]) == 2
    err = capsys.readouterr().err
    named = ", ".join(f for f in flags if f.startswith("--"))
    assert err.startswith(
        f"dahm {command}: error: {named} cannot be combined with a scene file, which holds the problem"
    )
    assert err.count("\n") == 1


def test_an_empty_plot_or_html_name_and_a_missing_bench_folder_are_exit_2(tmp_path, capsys):
    for option in ("--plot", "--html"):
        assert main(["solve", option, "", "--modules", "4"]) == 2
        assert capsys.readouterr().err == f"dahm solve: error: {option}: an empty file name; give one such as " + (
            "steps.png\n" if option == "--plot" else "answer.html\n"
        )
    out = tmp_path / "missing" / "bench"
    assert main(["bench", "--quick", "--parts", "table2", "--out", str(out)]) == 2
    assert capsys.readouterr().err == (
        f"dahm bench: error: argument --out: folder {str(out.parent)!r} does not exist (see dahm bench --help)\n"
    )
    assert not out.parent.exists()


@pytest.mark.parametrize("count", ["0", "-1"])
def test_bench_targets_below_one_are_a_usage_error(capsys, count):
    # 0 ended in a traceback (the median of no errors); -1 named "count", not the option.
    assert main(["bench", "--quick", "--parts", "table2", "--targets", count]) == 2
    assert capsys.readouterr().err == (
        f"dahm bench: error: --targets must be a positive integer, got {count} (see dahm bench --help)\n"
    )


def test_bench_out_must_be_a_folder(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    pytest.importorskip("tqdm")
    a_file = tmp_path / "notes.txt"
    a_file.write_text("kept")
    for path in (os.devnull, str(a_file)):
        assert main(["bench", "--quick", "--parts", "table2", "--out", path]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"dahm bench: error: argument --out: {path!r} is not a folder"), err
    assert a_file.read_text() == "kept"
    # An existing folder is a folder: the reports go into it.
    argv = ["bench", "--quick", "--parts", "table2", "--targets", "1", "--out", str(tmp_path)]
    assert main(argv) == 0
    assert (tmp_path / "summary.md").is_file()


@pytest.mark.parametrize(
    "argv",
    [
        ["solve", "--modules", "4", "--html"],
        ["solve", "--modules", "4", "--plot"],
        ["plan", "--modules", "4", "--html"],
        ["plan", "--modules", "4", "--plot"],
        ["view", "SCENE", "--html"],
    ],
    ids=["solve-html", "solve-plot", "plan-html", "plan-plot", "view-html"],
)
def test_a_fifo_or_device_as_output_is_refused_before_any_work(tmp_path, monkeypatch, capsys, argv):
    # --html on a FIFO waited for a reader forever, after the solve; --plot was refused only after it.
    def no_work(*args, **kwargs):
        raise AssertionError("worked before checking the output file")

    for name in ("solve", "plan", "view"):
        monkeypatch.setattr(cli, name, no_work)
    fifo = tmp_path / "out.png"
    os.mkfifo(fifo)
    argv = [str(write_scene(tmp_path, BASIC_SCENE)) if a == "SCENE" else a for a in argv]
    option = argv[-1]
    for path, kind in ((str(fifo), "FIFO"), (os.devnull, "character device")):
        assert main([*argv, path]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"dahm {argv[0]}: error: {option}: {path!r} is not a regular file (a {kind})"), err


@pytest.mark.parametrize("command", [["solve"], ["plan"], ["view", "--html", "scene.html"]])
def test_an_empty_scene_name_is_named(tmp_path, monkeypatch, capsys, command):
    # It was read as the current folder: ". is a folder, not a scene file".
    monkeypatch.chdir(tmp_path)
    assert main([*command, ""]) == 2
    assert capsys.readouterr().err == (
        f"dahm {command[0]}: error: scene: an empty file name; give a TOML scene file such as scene.toml\n"
    )


def test_multi_module_on_two_modules_says_the_default_k_and_takes_k(capsys):
    # The CLI had no --k: "k must be in 2..=2, got 3" named an option nobody could give.
    assert main(["solve", "--modules", "2", "--method", "multi-module", "--steps", "0"]) == 2
    assert capsys.readouterr().err == (
        "dahm solve: error: --k must be in 2..=2 (the number of modules), got 3 "
        "(multi-module's default k = 3 needs at least 3 modules)\n"
    )
    assert main(["solve", "--modules", "2", "--method", "multi-module", "--k", "2", "--steps", "0"]) in (0, 1)
    assert "method multi-module" in capsys.readouterr().out
    assert main(["solve", "--k", "1"]) == 2
    assert "--k must be an integer of at least 2, got 1" in capsys.readouterr().err


def _ignorable_flags() -> list[tuple[str, str, str, str]]:
    """(command, flag, value, method) for every flag of `dahm solve` and
    `dahm plan` whose option some method of the command ignores: the flag,
    a value other than its default and the first such method."""
    sub = next(a for a in cli.parser()._actions if isinstance(a, argparse._SubParsersAction))
    flaggable = set(NAMES) - set(READ_BY_ALL) - set(NOT_FLAGGED)
    cases = []
    for command in ("solve", "plan"):
        actions = {a.dest: a for a in sub.choices[command]._actions}
        methods = actions["method"].choices
        for dest, flag in sub.choices[command].get_default("flags").items():
            if dest not in flaggable:
                continue
            a = actions[dest]
            value = next(c for c in a.choices if c != a.default) if a.choices else str(a.default + 1)
            cases.append((command, flag, value, next(m for m in methods if dest not in METHOD_OPTIONS[m])))
    return cases


def test_every_ignored_option_warning_of_the_cli_names_its_flag(capsys):
    # The library's warnings named the Python option (max_loops) and the CLI rewrote their text
    # afterwards; now the CLI gives the library its flags' names and the warning is worded with them.
    cases = _ignorable_flags()
    assert {flag for _, flag, _, _ in cases} >= {"--max-loops", "--iterations", "--weight", "--k", "--mean"}
    for command, flag, value, method in cases:
        argv = [command, "--method", method, flag, value, "--modules", "6", "--steps", "0"]
        with warnings.catch_warnings():
            warnings.simplefilter("always")
            assert main(argv) in (0, 1), argv
        said = f"{flag} is ignored by method {method!r} (read by "
        assert capsys.readouterr().err.startswith(f"dahm: warning: {said}"), argv
        with warnings.catch_warnings():
            warnings.simplefilter("error", dahm.DahmWarning)  # python -W error
            assert main(argv) == 2, argv
        assert capsys.readouterr().err.startswith(f"dahm {command}: error: {said}"), argv
    # The names are the CLI's for its run only: the library's own call names the option.
    with pytest.warns(dahm.DahmWarning, match=r"^max_loops is ignored by method 'suthakorn'"):
        dahm.solve(dahm.Manipulator.vgt(3), dahm.Manipulator.vgt(3).forward([0, 0, 0]), method="suthakorn", max_loops=3)


def test_option_names_are_shown_as_given_within_the_block_only():
    m = dahm.Manipulator.vgt(3)
    with named_as({"budget": "--budget"}), pytest.warns(dahm.DahmWarning, match=r"^--budget is ignored by method"):
        dahm.solve(m, m.forward([1, 0, 0]), method="paper", budget=9)
    with pytest.raises(RuntimeError), named_as({"budget": "--budget"}):
        raise RuntimeError
    with pytest.warns(dahm.DahmWarning, match=r"^budget is ignored by method 'paper' \(read by refine\)$"):
        dahm.solve(m, m.forward([1, 0, 0]), method="paper", budget=9)


@pytest.mark.parametrize(
    ("argv", "said"),
    [
        (["plan", "--divisions", "33"], "dahm plan: error: --divisions must be an even number >= 32"),
        (["solve", "--divisions", "30"], "dahm solve: error: --divisions must be an even number >= 32"),
        (["--divisions", "30"], "dahm solve: error: --divisions must be an even number >= 32"),
        (["plan", "no-such.toml"], "dahm plan: error: scene file no-such.toml does not exist"),
        (["view", "no-such.toml", "--html", "v.html"], "dahm view: error: scene file no-such.toml does not exist"),
    ],
)
def test_every_subcommand_names_itself_in_its_errors(tmp_path, monkeypatch, capsys, argv, said):
    # The library's errors were printed 'dahm: error: ...' where argparse's said 'dahm plan: error: ...'.
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(said) and err.count("\n") == 1, err


def test_the_cores_errors_name_the_flags_of_the_command(capsys):
    # The core's option checks named the Python option ("k must be in 2..=20 ..."), where the user typed --k;
    # they mark it (`k`), and under the CLI each marked option that is a flag of the command is named so.
    assert main(["solve", "--method", "multi-module", "--k", "50", "--steps", "0"]) == 2
    assert capsys.readouterr().err == "dahm solve: error: --k must be in 2..=20 (the number of modules), got 50\n"
    # dahm plan has no --k: the option keeps its own name, without the marks.
    assert main(["plan", "--method", "multi-module", "--modules", "2"]) == 2
    assert capsys.readouterr().err.startswith("dahm plan: error: k must be in 2..=2 (the number of modules), got 3 ")


def test_the_cores_marked_options_read_as_the_library_names_them_outside_the_cli():
    m = dahm.Manipulator.vgt(4)
    target = m.forward([1, 2, 3, 4])
    with pytest.raises(dahm.InvalidInputError, match=r"^k must be in 2\.\.=4 \(the number of modules\), got 9$"):
        dahm.solve(m, target, method="multi-module", k=9)
    with pytest.raises(dahm.InvalidInputError, match=r"^L must be a length from 0 to 1e9, got 1e\+?300$"):
        dahm.solve(m, target, L=1e300)
    with named_as({"L": "--length"}), pytest.raises(dahm.InvalidInputError, match=r"^--length must be a length"):
        dahm.solve(m, target, L=1e300)
