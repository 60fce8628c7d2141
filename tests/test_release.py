"""What a release carries: the licence, the package metadata, the citation, the changelog, a version taken
from git that ``spacebot --version`` prints, and the sources' hash that keys a sweep's trials."""

from __future__ import annotations

import importlib.metadata
import shutil
import sys
from pathlib import Path

import pytest

from spacebot import _provenance, _version
from spacebot.apps.cli import main
from spacebot.examples import EXAMPLES
from spacebot.sim.config import TrialConfig
from tests.conftest import ROOT

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

PAPER_TITLE = (
    "Simultaneous Control for End-Point Motion and Vibration Suppression of a Space Robot Based on Simple Dynamic Model"
)


def _pyproject() -> dict:
    with (ROOT / "pyproject.toml").open("rb") as f:
        return tomllib.load(f)


def test_the_licence_is_bsd_2_clause() -> None:
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 2-Clause License")
    assert "Copyright (c) 2026, the spacebot developers" in text
    assert "Redistribution and use in source and binary forms, with or without" in text
    assert "1. Redistributions of source code must retain the above copyright notice" in text
    assert "2. Redistributions in binary form must reproduce the above copyright notice" in text
    assert "3." not in text and "Neither the name" not in text  # the BSD-3-Clause's endorsement clause
    assert 'THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"' in text


def test_the_metadata_names_the_licence_the_authors_and_the_project_urls() -> None:
    project = _pyproject()["project"]
    assert project["license"] == "BSD-2-Clause" and project["license-files"] == ["LICENSE"]
    assert project["authors"] == [{"name": "the spacebot developers"}]
    urls = project["urls"]
    assert {"Homepage", "Source", "Documentation", "Changelog"} <= set(urls) and len(urls) == 5  # and the tracker
    assert all(
        url.startswith(("https://github.com/spacebot-dev/", "https://spacebot-dev.github.io/")) for url in urls.values()
    )
    classifiers = set(project["classifiers"])
    assert {
        "Development Status :: 3 - Alpha",
        "Intended Audience :: Science/Research",
        "Programming Language :: Python :: 3",
        "Programming Language :: C++",
        "Topic :: Scientific/Engineering :: Physics",
    } <= classifiers
    assert {f"Programming Language :: Python :: 3.{minor}" for minor in range(10, 14)} <= classifiers
    # PEP 639: a licence expression and a licence classifier exclude each other
    assert not [c for c in classifiers if c.startswith("License ::")]
    assert project["keywords"]


def test_the_installed_metadata_carries_the_licence() -> None:
    meta = importlib.metadata.metadata("spacebot")
    if "License-Expression" not in meta:
        pytest.skip("the installed metadata predates the licence expression: rebuild with `pip install -e .`")
    assert meta["License-Expression"] == "BSD-2-Clause"
    assert "Project-URL" in meta


def test_the_version_comes_from_git_through_the_build() -> None:
    data = _pyproject()
    assert "version" not in data["project"] and data["project"]["dynamic"] == ["version"]
    assert any(r.startswith("setuptools-scm") for r in data["build-system"]["requires"])
    build = data["tool"]["scikit-build"]
    assert build["metadata"]["version"]["provider"] == "scikit_build_core.metadata.setuptools_scm"
    scm = data["tool"]["setuptools_scm"]
    assert scm["version_file"] == "spacebot/_scm_version.py" and scm["fallback_version"]
    # the written file is the one spacebot._version reads, kept out of git and shipped all the same
    assert "spacebot._scm_version" in (ROOT / "spacebot" / "_version.py").read_text()
    assert scm["version_file"] in (ROOT / ".gitignore").read_text().splitlines()
    assert scm["version_file"] in build["sdist"]["include"]


def test_the_version_file_template_makes_a_plain_module() -> None:
    text = _pyproject()["tool"]["setuptools_scm"]["version_file_template"].format(version="1.2.3")
    namespace: dict[str, object] = {}
    exec(compile(text, "_scm_version.py", "exec"), namespace)
    assert namespace["__version__"] == "1.2.3"
    assert "TYPE_CHECKING" not in text and text.endswith("\n")


def test_without_a_version_file_the_version_is_the_installed_one(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "spacebot._scm_version", None)  # import fails: a tree never built
    assert _version._version() == importlib.metadata.version("spacebot")


def test_without_a_version_file_or_an_installed_package_the_version_is_unknown(monkeypatch: pytest.MonkeyPatch) -> None:
    def not_installed(name: str) -> str:
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setitem(sys.modules, "spacebot._scm_version", None)
    monkeypatch.setattr(_version, "version", not_installed)
    assert _version._version() == _version.UNKNOWN_VERSION == "0+unknown"


def test_version_option_prints_the_installed_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out == f"spacebot {importlib.metadata.version('spacebot')}\n"


def test_the_citation_file_cites_the_software_and_the_paper() -> None:
    import yaml

    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert cff["license"] == "BSD-2-Clause" and cff["authors"] and cff["message"]
    papers = [r for r in cff["references"] if r["type"] == "article"]
    assert [" ".join(p["title"].split()) for p in papers] == [PAPER_TITLE]
    assert papers[0]["authors"]


def test_the_changelog_keeps_a_changelog() -> None:
    text = (ROOT / "CHANGELOG.md").read_text()
    lines = text.splitlines()
    assert lines[0] == "# Changelog" and "https://keepachangelog.com/en/1.1.0/" in text
    assert "## [Unreleased]" in lines and any(line.startswith("## [0.1.0] - ") for line in lines)
    assert {"### Added", "### Changed", "### Fixed"} <= set(lines)
    assert any(line.startswith("[Unreleased]: https://") for line in lines)


def _copy_sources(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
    return dst


def test_the_source_hash_changes_with_any_source_file(tmp_path: Path) -> None:
    tree = _copy_sources(_provenance.PACKAGE_DIR, tmp_path / "a" / "spacebot")
    before = _provenance.source_tree_hash(tree)
    assert _provenance.source_tree_hash(_copy_sources(tree, tmp_path / "b" / "spacebot")) == before  # where it is
    files = _provenance.source_files(tree)
    assert "dynamics.py" in files and "sim/_loop/core.cpp" in files and "sim/_loop/CMakeLists.txt" in files

    def changed(edit: Path, text: bytes) -> str:
        old = edit.read_bytes()
        edit.write_bytes(old + text)
        try:
            return _provenance.source_tree_hash(tree)
        finally:
            edit.write_bytes(old)

    assert changed(tree / "control" / "laws.py", b"\n") != before
    assert changed(tree / "sim" / "_loop" / "loop.hpp", b" ") != before
    assert changed(tree / "sim" / "_loop" / "CMakeLists.txt", b"#") != before
    assert _provenance.source_tree_hash(tree) == before
    (tree / "control" / "laws.py").rename(tree / "control" / "laws2.py")
    assert _provenance.source_tree_hash(tree) != before  # a renamed module
    (tree / "control" / "laws2.py").rename(tree / "control" / "laws.py")
    (tree / "new.py").write_text("")
    assert _provenance.source_tree_hash(tree) != before  # even an empty one
    (tree / "new.py").unlink()


def test_the_source_hash_skips_caches_builds_and_other_files(tmp_path: Path) -> None:
    tree = _copy_sources(_provenance.PACKAGE_DIR, tmp_path / "spacebot")
    before = _provenance.source_tree_hash(tree)
    (tree / "__pycache__").mkdir(exist_ok=True)
    (tree / "__pycache__" / "x.py").write_text("x = 1\n")
    (tree / "sim" / "_loop" / "build").mkdir()
    (tree / "sim" / "_loop" / "build" / "gen.cpp").write_text("int x;\n")
    (tree / "sim" / "_loop" / "out-of-tree").mkdir()
    (tree / "sim" / "_loop" / "out-of-tree" / "CMakeCache.txt").write_text("")
    (tree / "sim" / "_loop" / "out-of-tree" / "gen.cpp").write_text("int y;\n")
    (tree / ".ipynb_checkpoints").mkdir()
    (tree / ".ipynb_checkpoints" / "y.py").write_text("")
    (tree / "notes.md").write_text("not code\n")
    (tree / "sim" / "_loop" / "_core.so").write_bytes(b"\x7fELF")
    assert _provenance.source_tree_hash(tree) == before


def test_the_source_hash_is_computed_once_per_process(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[Path] = []

    def counted(root: Path) -> str:
        calls.append(root)
        return "0" * 64

    monkeypatch.setattr(_provenance, "source_tree_hash", counted)
    _provenance.source_hash.cache_clear()
    try:
        assert _provenance.source_hash() == _provenance.source_hash() == "0" * 64
        assert calls == [_provenance.PACKAGE_DIR]
    finally:
        _provenance.source_hash.cache_clear()


def test_a_sweep_trial_key_holds_the_source_hash(monkeypatch: pytest.MonkeyPatch) -> None:
    from spacebot.analysis.sweep import spec

    config = TrialConfig()
    keys = set()
    for sources in ("0" * 64, "1" * 64):
        monkeypatch.setattr(spec, "source_hash", lambda sources=sources: sources)
        keys.add(spec.trial_hash(config))
    assert len(keys) == 2


@pytest.mark.slow
def test_the_core_commands_need_no_extra_and_a_sweep_says_which_to_install(tmp_path: Path) -> None:
    """Without Dask, pandas, pyarrow or Jupyter (a base install): compare, trial and report run; sweep is one line."""
    import subprocess

    code = (
        "import sys\n"
        "for m in ('pandas', 'dask', 'distributed', 'pyarrow', 'nbformat', 'nbclient', 'ipykernel'):\n"
        "    sys.modules[m] = None\n"
        "from spacebot.apps.cli import main\n"
        "out = sys.argv[1]\n"
        "print(main(['compare', '--duration', '0.2', '--quiet', '--out', out]),\n"
        "      main(['trial', '--duration', '0.2', '--quiet', '--out', out]), main(['report']),\n"
        "      main(['sweep', sys.argv[2], '--dry-run']))\n"
    )
    spec = EXAMPLES / "gains_sweep.toml"
    done = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path), str(spec)], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "0 0 0 2"
    assert (
        "spacebot: error: sweeps need distributed, which is not installed: pip install 'spacebot[sweep]'" in done.stderr
    )


def test_the_shipped_examples_are_found_by_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`--config paper` and `sweep gains_sweep` read the files shipped in the package, from any folder."""
    from spacebot.apps.cli import main
    from spacebot.examples import example_names
    from spacebot.sim.trial import load_trial

    assert example_names() == ["baselines_duration", "baselines_model_error", "gain_map", "gains_sweep", "paper"]
    assert main(["trial", "--config", "paper", "--duration", "0.2", "--quiet", "--out", str(tmp_path)]) == 0
    assert load_trial(tmp_path / "simultaneous.npz").meta.config.sensors.preset == "lab"  # paper.toml's sensors
    assert main(["sweep", "gains_sweep", "--dry-run"]) == 0
    assert "valid: 100 distinct trials" in capsys.readouterr().out
    assert main(["trial", "--config", "papr"]) == 2
    err = capsys.readouterr().err
    assert "'papr' is neither a file nor a shipped example" in err and "gains_sweep, paper" in err


@pytest.mark.slow
def test_what_the_commands_write_is_ignored_by_git(tmp_path: Path) -> None:
    """Run from a checkout, compare and trial write only where .gitignore keeps them out of `git status`."""
    import subprocess

    from spacebot.apps.cli import main

    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    shutil.copy(ROOT / ".gitignore", tmp_path / ".gitignore")
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(tmp_path)
        assert main(["compare", "--duration", "0.2", "--quiet"]) == 0  # into runs/compare
        assert main(["trial", "--duration", "0.2", "--quiet"]) == 0
    status = subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=all"], cwd=tmp_path, capture_output=True, text=True
    ).stdout.split("\n")
    assert [line for line in status if line and not line.endswith(".gitignore")] == []
    assert (tmp_path / "runs" / "compare" / "fig9.png").is_file()
