"""Checks that docs/algorithm.md §15.4 names every place the Rust code
(core and bindings, test code excluded) can panic: each `.expect(`,
`.unwrap()`, `unreachable!`, `panic!`, `todo!`, `unimplemented!` and
`assert!` (not `debug_assert!`). A site is its file and its text: the
message of an `expect`/`unreachable!`/`panic!`/`assert!`, else its line
(whitespace collapsed), so moving lines changes nothing; the sites of
one text in one file are one. §15.4's table
names sites in rows `| files | texts | why |`, each file and text in
backquotes: every text in every file of its row. Prints the sites the
table misses and the rows naming no site; exits 1 if there is one.

    python scripts/check_panics.py [--list]
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# Each source tree and how §15.4 names its files: the core's as in §9, the bindings' with `py/`.
SOURCES = {"crates/dahm-core/src": "", "crates/dahm-py/src": "py/"}
DOC = ROOT / "docs/algorithm.md"
SECTION = "### 15.4"

# Blanked by `masked`: comments, and the insides of string and char literals.
LEXEME = re.compile(
    r"""//[^\n]*|/\*.*?\*/|r(\#*)".*?"\1|b?"(?:\\.|[^"\\])*"|b?'(?:\\.|[^'\\])'""",
    re.S,
)
PANIC = re.compile(
    r"\.(?:expect|unwrap)\s*\(|\b(?:unreachable|panic|todo|unimplemented|assert|assert_eq|assert_ne)!\s*\("
)
TEST_ITEM = re.compile(r"#\[cfg\((?:test|all\([^\]]*\btest\b[^\]]*\))\)\]")
MESSAGE = re.compile(r'\s*"((?:\\.|[^"\\])*)"')


def blank(s: str) -> str:
    """`s` as spaces, its line breaks kept."""
    return re.sub(r"[^\n]", " ", s)


def masked(text: str) -> str:
    """`text` with comments and literals' contents blanked (same length, same lines)."""

    def literal(m: re.Match[str]) -> str:
        s = m.group(0)
        if s.startswith("/"):
            return blank(s)
        q = s[-1] if s[-1] in "\"'" else '"'
        a, b = s.index(q), s.rindex(q)
        return s[: a + 1] + blank(s[a + 1 : b]) + s[b:]

    return LEXEME.sub(literal, text)


def item_end(code: str, i: int) -> int:
    """The end of the item starting at `i`: its `;` or its closing brace."""
    depth = 0
    for j in range(i, len(code)):
        c = code[j]
        if c in "([":
            depth += 1
        elif c in ")]":
            depth -= 1
        elif c == ";" and depth == 0:
            return j + 1
        elif c == "{":
            depth, k = 1, j + 1
            while depth:
                depth += {"{": 1, "}": -1}.get(code[k], 0)
                k += 1
            return k
    return len(code)


def test_parts(file: Path, code: str) -> tuple[list[tuple[int, int]], list[Path]]:
    """The `#[cfg(test)]` items of a file, and the files of its `#[cfg(test)] mod x;`."""
    spans, files = [], []
    here = file.parent if file.name in ("mod.rs", "lib.rs") else file.with_suffix("")
    for m in TEST_ITEM.finditer(code):
        end = item_end(code, m.end())
        spans.append((m.start(), end))
        child = re.match(r"\s*(?:pub(?:\([a-z]+\))?\s+)?mod\s+([a-z_0-9]+)\s*;", code[m.end() : end])
        if child:
            files += [here / f"{child[1]}.rs", here / child[1]]
    return spans, files


def sources(src: Path) -> dict[Path, tuple[str, str]]:
    """The files of a crate's source tree but its test modules' files: each
    file's text, and its code (`masked`, its `#[cfg(test)]` items blanked too)."""
    texts = {f: f.read_text() for f in sorted(src.rglob("*.rs"))}
    codes = {f: masked(t) for f, t in texts.items()}
    parts = {f: test_parts(f, c) for f, c in codes.items()}
    tested = [t for _, files in parts.values() for t in files]
    out = {}
    for f, code in codes.items():
        if any(f == t or t in f.parents for t in tested):
            continue
        for a, b in parts[f][0]:
            code = code[:a] + blank(code[a:b]) + code[b:]
        out[f] = (texts[f], code)
    return out


def sites() -> dict[tuple[str, str], list[int]]:
    """Every panic site outside test code: (file, text) -> its lines."""
    found: dict[tuple[str, str], list[int]] = {}
    for tree, prefix in SOURCES.items():
        for f, (text, code) in sources(ROOT / tree).items():
            for m in PANIC.finditer(code):
                line = text.count("\n", 0, m.start()) + 1
                msg = MESSAGE.match(text, m.end())
                if not msg and "assert" in m[0]:
                    # `assert!(cond, "why")`: its message follows the condition.
                    msg = re.search(r',\s*"((?:\\.|[^"\\])*)"', text[m.end() : item_end(code, m.end() - 1)])
                if msg:
                    site = msg[1]
                else:
                    start = text.rfind("\n", 0, m.start()) + 1
                    site = " ".join(text[start : text.find("\n", m.start())].split())
                found.setdefault((prefix + str(f.relative_to(ROOT / tree)), site), []).append(line)
    return found


def cells(row: str) -> list[str]:
    """A table row's cells, a `|` inside backquotes kept."""
    out, cell, code = [], "", False
    for c in row.strip().strip("|"):
        if c == "`":
            code = not code
        if c == "|" and not code:
            out.append(cell.strip())
            cell = ""
        else:
            cell += c
    return out + [cell.strip()]


def named() -> set[tuple[str, str]]:
    """The (file, text) pairs §15.4's table names: each text of a row in each of its files."""
    doc = DOC.read_text()
    start = doc.index(SECTION)
    end = doc.find("\n#", start + len(SECTION))
    pairs = set()
    for row in doc[start:end].splitlines():
        if row.startswith("| `"):
            files, texts = (re.findall(r"`([^`]+)`", c) for c in cells(row)[:2])
            pairs |= {(f, t) for f in files for t in texts}
    return pairs


def report(problems: list[str], passed: str) -> int:
    """Prints the problems found, or `passed` when there is none; the exit status."""
    print("\n".join(problems) if problems else passed)
    return 1 if problems else 0


def main() -> int:
    found, rows = sites(), named()
    if "--list" in sys.argv:
        for (f, s), lines in sorted(found.items()):
            print(f"{f}:{','.join(map(str, lines))}: {s}")
    problems = [
        f"{f}:{found[f, s][0]}: a panic site docs/algorithm.md §15.4 does not name: `{s}`"
        for f, s in sorted(set(found) - rows)
    ] + [f"docs/algorithm.md §15.4 names a panic site that is not in {f}: `{s}`" for f, s in sorted(rows - set(found))]
    return report(problems, f"panics: {len(found)} sites, each named in docs/algorithm.md §15.4")


if __name__ == "__main__":
    sys.exit(main())
