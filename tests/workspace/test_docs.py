"""The documentation stands on its own in a fresh clone: its links resolve, it names no file outside
the repository, and no committed text carries a path of the machine it was written on.

- every relative Markdown link (and image) of ``README.md`` and ``docs/`` points to an existing file,
  and a ``#fragment`` to a heading of that file;
- every repository path (``docs/...``, ``tests/...``, ``ros2_ws/...``) named in the docs exists, and
  every dotted module reference (``dlgp_sim.simulation.Simulation``) names an existing module and a
  name defined in it, so that the docs follow when code moves;
- no committed file refers to the shared folder of the machine the project was developed on (the
  specification is the project's own, in ``docs/spec/``);
- no committed text file (docs, README, CSVs, JSON fixtures, package metadata) contains an absolute
  path of a machine (``/work/``, ``/root/``, ``/home/``, ``/tmp/``).
"""

from __future__ import annotations

import ast
import re
import subprocess
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "ros2_ws" / "src"
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]

#: Text files whose content is data or prose, checked for machine paths (sources may build paths).
TEXT_SUFFIXES = {".md", ".csv", ".json", ".yaml", ".yml", ".txt", ".cfg", ".toml", ".xml"}
TEXT_NAMES = {"Makefile", "Dockerfile", ".gitignore", ".dockerignore"}
BINARY_SUFFIXES = {".png", ".gif", ".mp4", ".jpg", ".jpeg", ".mcap", ".db3", ".stl", ".dae"}
SKIPPED_DIRS = {
    ".git",
    ".venv",
    "build",
    "install",
    "log",
    "out",
    "__pycache__",
    ".mypy_cache",
    ".pytest_cache",
}

#: An absolute path of a machine: a root directory at the start of a path, not inside a relative one.
MACHINE_PATH = re.compile(r"(?<![\w.~/$-])/(?:work|root|home|tmp)/")
#: The shared folder (written in two pieces so that this file does not match itself).
SHARED = re.compile(r"(?<![\w-])" + "shared" + r"/")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
REPO_PATH = re.compile(r"(?<![\w./-])((?:docs|tests|ros2_ws|docker)/[\w./-]*[\w/])")
MODULE_REF = re.compile(r"(?<![\w.])(dlgp_[a-z]+(?:\.[A-Za-z_]\w*)+)")


def committed_files() -> list[Path]:
    """Files of the repository: ``git ls-files`` in a clone, else a walk without build and tool output."""
    try:
        listed = subprocess.run(
            ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True, timeout=60
        ).stdout.decode()
        files = [ROOT / name for name in listed.split("\0") if name]
        return [f for f in files if f.is_file()]
    except (OSError, subprocess.SubprocessError):
        return [
            p
            for p in ROOT.rglob("*")
            if p.is_file() and not SKIPPED_DIRS & set(p.relative_to(ROOT).parts[:-1])
        ]


def text_files() -> list[Path]:
    return [
        p
        for p in committed_files()
        if p.suffix not in BINARY_SUFFIXES and (p.suffix in TEXT_SUFFIXES or p.name in TEXT_NAMES)
    ]


def without_code(markdown: str) -> str:
    """The Markdown text without fenced code blocks and inline code (links there are not links)."""
    text = re.sub(r"^```.*?^```", "", markdown, flags=re.M | re.S)
    return re.sub(r"`[^`\n]*`", "", text)


@cache
def anchors(path: Path) -> set[str]:
    """GitHub's anchors of the headings of a Markdown file (duplicates get -1, -2, ...)."""
    seen: dict[str, int] = {}
    out = set()
    for line in re.sub(r"^```.*?^```", "", path.read_text(), flags=re.M | re.S).splitlines():
        match = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not match:
            continue
        slug = re.sub(r"[^\w\- ]", "", match.group(1).strip().lower()).replace(" ", "-")
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        out.add(slug if count == 0 else f"{slug}-{count}")
    return out


def broken_links(doc: Path) -> list[str]:
    errors = []
    for target in LINK.findall(without_code(doc.read_text())):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):
            continue  # https:, mailto: ...
        file_part, _, fragment = target.partition("#")
        dest = (doc.parent / file_part).resolve() if file_part else doc
        if not dest.exists():
            errors.append(f"{target}: no such file")
        elif fragment and dest.suffix == ".md" and fragment not in anchors(dest):
            errors.append(f"{target}: no heading #{fragment}")
    return errors


@cache
def defined_names(module: Path) -> frozenset[str]:
    """Top-level names of a module: definitions, assignments and imports."""
    names: set[str] = set()
    for node in ast.parse(module.read_text()).body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.Import | ast.ImportFrom):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
    return frozenset(names)


def module_reference_error(ref: str) -> str | None:
    """Why ``pkg.module[.name...]`` does not resolve in the sources, or None."""
    parts = ref.split(".")
    here = SRC / parts[0] / parts[0]
    if not here.is_dir():
        return f"{ref}: no package {parts[0]}"
    for i, part in enumerate(parts[1:], start=1):
        if (here / part).is_dir():
            here = here / part
            continue
        module = here / f"{part}.py"
        if module.is_file():
            name = parts[i + 1] if i + 1 < len(parts) else None
            if name is not None and name not in defined_names(module):
                return f"{ref}: {module.relative_to(ROOT)} defines no {name}"
            return None
        init = here / "__init__.py"
        if init.is_file() and part in defined_names(init):
            return None
        return f"{ref}: no module {part} in {here.relative_to(ROOT)}"
    return None


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_point_to_existing_files_and_headings(doc: Path) -> None:
    assert not broken_links(doc)


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_repository_paths_and_modules_named_in_the_docs_exist(doc: Path) -> None:
    text = doc.read_text()
    missing = sorted({p for p in REPO_PATH.findall(text) if not (ROOT / p).exists()})
    unresolved = sorted({e for r in MODULE_REF.findall(text) if (e := module_reference_error(r))})
    assert not missing, f"{doc.name} names paths that do not exist: {missing}"
    assert not unresolved, f"{doc.name}: {unresolved}"


def test_docs_named_in_the_sources_exist() -> None:
    named = {
        (path.relative_to(ROOT), ref)
        for path in committed_files()
        if path.suffix in {".py", ".json", ".xml", ".toml", ".cfg"} or path.name == "Makefile"
        for ref in re.findall(r"(?<![\w/.-])(docs/[\w/.-]*\.md)", path.read_text(errors="replace"))
    }
    assert named, "the sources name no doc at all: the pattern is broken"
    assert not sorted((str(p), r) for p, r in named if not (ROOT / r).is_file())


def test_no_file_refers_to_the_shared_folder() -> None:
    found = [
        f"{path.relative_to(ROOT)}:{n}"
        for path in committed_files()
        if path.suffix not in BINARY_SUFFIXES
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), start=1)
        if SHARED.search(line)
    ]
    assert not found


def test_no_absolute_machine_path_in_committed_text() -> None:
    files = text_files()
    assert any(p.suffix == ".csv" for p in files) and any(p.name == "README.md" for p in files)
    found = [
        f"{path.relative_to(ROOT)}:{n}: {line.strip()[:120]}"
        for path in files
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), start=1)
        if MACHINE_PATH.search(line)
    ]
    assert not found


@pytest.mark.parametrize(
    ("line", "machine"),
    [
        ("--out /work/t1-cont/benchmarks.md", True),
        ('"command": "x --figures /tmp/abc"', True),
        ("see /home/user/x and", True),
        ("(/root/.cache/pip)", True),
        ("--out $SCRATCH/benchmarks.md", False),
        ("../../tmp/x is relative", False),
        ("docs/benchmarks/work/x", False),
        ("http://example.org/work/x", False),
    ],
)
def test_the_machine_path_pattern(line: str, machine: bool) -> None:
    assert bool(MACHINE_PATH.search(line)) is machine


def test_the_link_check_finds_broken_links_and_anchors(tmp_path: Path) -> None:
    (tmp_path / "b.md").write_text("# A heading (with `code`)\n\n## Twice\n\n## Twice\n")
    doc = tmp_path / "a.md"
    doc.write_text(
        "[ok](b.md) [anchor](b.md#a-heading-with-code) [second](b.md#twice-1) [web](https://x.org/y)\n"
        "`[code](nowhere.md)` [missing](c.md) ![picture](d.png) [bad anchor](b.md#nope)\n"
        "```\n[in a block](nowhere.md)\n```\n"
    )
    assert broken_links(doc) == ["c.md: no such file", "d.png: no such file", "b.md#nope: no heading #nope"]


def test_the_module_check_finds_moved_modules_and_names() -> None:
    assert module_reference_error("dlgp_sim.simulation.Simulation") is None
    assert module_reference_error("dlgp_bench.tables.baseline_runs.code_fingerprint") is None
    assert module_reference_error("dlgp_interfaces.camera") is None
    assert module_reference_error("dlgp_sim.camera") is not None  # moved to dlgp_interfaces
    assert module_reference_error("dlgp_planner.messages") is not None  # now dlgp_interfaces.block_poses
    assert module_reference_error("dlgp_control.panda.TAU_MAX") is not None  # in dlgp_description.panda
    assert module_reference_error("dlgp_nothing.x") is not None
