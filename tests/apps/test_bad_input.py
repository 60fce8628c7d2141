"""Bad values, files and logs from elsewhere: one ``spacebot: error:`` line (exit status 2) naming what was
wrong, before anything is simulated; naming a robot anywhere gives that robot's own trial.

Values that pass no sane check (inf seeds, NaN counts, words in vectors, overflowing numbers, a log too
big for memory, a bare ``true`` where a word is meant), files that are not UTF-8, a sweep spec that
inherits any of these, ``--set robot=...`` against ``--robot``, a log whose URDF names local files, and a
companion file that gives a joint two roles.
"""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
from pathlib import Path
from typing import Any

import pytest

import spacebot
from spacebot.analysis.sweep import parse_spec
from spacebot.apps.cli import _run, main
from spacebot.errors import ParameterError, SpacebotError, URDFError
from spacebot.model.companion import Companion
from spacebot.model.meshes import UntrustedMeshError, resolve_trusted_mesh, with_trusted_meshes
from spacebot.model.registry import get_robot, robot_defaults, robot_path
from spacebot.model.robot import URDF_DIR, load_robot
from spacebot.sim.config import TrialConfig, with_overrides
from spacebot.sim.setup import MAX_LOG_VALUES, check_log_size, default_config, log_columns
from spacebot.sim.trial import Trial
from spacebot.viz.errors import ViewerError
from spacebot.viz.model import view_model_of_robot
from tests.conftest import forbid_simulation, ideal_config, one_error_line

SHORT = ["--duration", "0.2", "--quiet"]


def copy_robot(tmp_path: Path, name: str = "paper") -> Path:
    """A copy of robot ``name``'s URDF and companion file in tmp_path; returns the URDF's path."""
    urdf = robot_path(name)
    shutil.copy(urdf, tmp_path / urdf.name)
    companion = urdf.with_name(urdf.name.removesuffix(".urdf") + ".spacebot.json")
    shutil.copy(companion, tmp_path / companion.name)
    return tmp_path / urdf.name


# --- item 3: values that pass no sane check ----------------------------------------------------------


@pytest.mark.parametrize(
    ("setting", "words"),
    [
        ("sensors.seed=inf", ["sensors.seed", "integer", "inf"]),
        ("substeps=nan", ["substeps", "integer", "nan"]),
        ('trajectory.direction=["a",0,0]', ["trajectory.direction", "3 finite numbers", "'a'"]),
        ("controller.D_c=inf", ["controller.D_c", "out of range", "[0, inf)"]),
        ("controller.D_q=1e400", ["controller.D_q", "1e400", "beyond the range of a float"]),
        (
            "controller.feedback=true",
            ["controller.feedback", "estimated, true", "--set 'controller.feedback=\"true\"'"],
        ),
        ("estimator.kind=1", ["estimator.kind", "eq19, observer"]),
    ],
)
def test_a_bad_set_value_is_one_error_line_before_simulating(
    setting: str, words: list[str], monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    forbid_simulation(monkeypatch)
    assert main(["trial", *SHORT, "--out", str(tmp_path), "--set", setting]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert all(w in line for w in words), line
    assert list(tmp_path.iterdir()) == []


def test_the_quoted_word_is_what_the_hint_says(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Following the hint (``--set 'controller.feedback="true"'``) runs the trial on the true φ̇_f."""
    argv = ["trial", *SHORT, "--out", str(tmp_path), "--set", 'controller.feedback="true"']
    (config,) = _captured_configs(monkeypatch, argv)
    assert config.controller.feedback == "true"


def test_a_config_file_that_is_not_utf8_is_named(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    forbid_simulation(monkeypatch)
    config = tmp_path / "latin1.toml"
    config.write_bytes("duration_s = 0.2  # réglage\n".encode("latin-1"))
    assert main(["trial", "--quiet", "--config", str(config), "--out", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert str(config) in line and "not UTF-8" in line and "0xe9" in line


@pytest.mark.parametrize("which", ["urdf", "companion"])
def test_a_robot_file_that_is_not_utf8_is_named(
    which: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    forbid_simulation(monkeypatch)
    urdf = copy_robot(tmp_path)
    bad = urdf if which == "urdf" else urdf.with_name("paper_robot.spacebot.json")
    bad.write_bytes(bad.read_bytes() + b"\xff")
    assert main(["trial", *SHORT, "--robot", str(urdf), "--out", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert str(bad) in line and "not UTF-8" in line and "0xff" in line


def test_view_with_a_urdf_that_is_not_utf8_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = spacebot.run_trial(ideal_config(duration_s=0.05)).save(tmp_path / "t.npz")
    urdf = copy_robot(tmp_path)
    urdf.write_bytes(urdf.read_bytes() + b"\xff")
    assert main(["view", str(log), "--urdf", str(urdf), "--html", str(tmp_path / "t.html")]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert str(urdf) in line and "not UTF-8" in line
    assert not (tmp_path / "t.html").exists()


def test_the_log_size_cap_is_rows_times_columns() -> None:
    """A trial whose log holds MAX_LOG_VALUES values is run; one row more is refused, with its size in GB."""
    robot = get_robot("paper")
    columns = log_columns(robot)
    arrays = robot.model.nq + robot.model.nv + 3 + 3 + 2 * robot.n_app + robot.n_app + 3 + 2 * robot.n_arm + 6
    assert columns == arrays + robot.n_app  # and the tip deflection, l_f sin φ_f per joint
    period = 1e-4
    rows_allowed = MAX_LOG_VALUES // columns
    fits = ideal_config(duration_s=(rows_allowed - 1) * period, control_period_s=period)
    too_long = ideal_config(duration_s=rows_allowed * period, control_period_s=period)
    assert fits.n_steps + 1 == rows_allowed and too_long.n_steps + 1 == rows_allowed + 1
    check_log_size(fits, robot)
    with pytest.raises(ParameterError, match=r"above the limit of 4 GB") as info:
        check_log_size(too_long, robot)
    assert f"{rows_allowed + 1:,} rows × {columns} columns" in str(info.value)


def test_a_log_too_big_for_memory_is_refused_before_allocating(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def no_plant(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("the plant was built before the log's size was checked")

    monkeypatch.setattr("spacebot.sim.setup.Plant", no_plant)
    args = ["--set", "duration_s=3600", "--set", "control_period_s=1e-5"]
    assert main(["trial", "--quiet", *args, "--out", str(tmp_path)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "360,000,001 rows" in line and "GB" in line and "limit of 4 GB" in line and "duration_s" in line


@pytest.mark.parametrize(
    ("axis", "values", "words"),
    [
        ("sensors.seed", [1, math.inf], ["grid.sensors.seed", "integer", "inf"]),
        ("substeps", [1, math.nan], ["grid.substeps", "integer", "nan"]),
        ("trajectory.direction", [[1, 0, 0], ["a", 0, 0]], ["grid.trajectory.direction", "finite numbers"]),
        ("controller.D_c", [1.0, math.inf], ["grid.controller.D_c", "out of range"]),
        ("controller.feedback", [True], ["grid.controller.feedback", "write it in quotes"]),
        ("duration_s", [1.0, 3600.0], ["duration_s = 3600.0", "GB", "limit"]),
    ],
)
def test_a_sweep_axis_with_a_bad_value_is_refused_before_any_trial(
    axis: str,
    values: list[Any],
    words: list[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    def no_cluster(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("a cluster was started for a spec that should have been refused")

    monkeypatch.setattr("spacebot.analysis.sweep.runner.dask_client", no_cluster)
    spec = tmp_path / "bad.toml"
    base = "[base]\ncontrol_period_s = 1e-5\nestimator.cutoff_hz = 5\n" if axis == "duration_s" else ""
    spec.write_text(f"{base}[grid]\n'{axis}' = {_toml_list(values)}\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "sweep spec" in line and all(w in line for w in words), line
    assert not (tmp_path / "out" / "results.parquet").exists()


def _toml_list(values: list[Any]) -> str:
    def one(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float) and math.isnan(v):
            return "nan"
        if isinstance(v, float) and math.isinf(v):
            return "inf"
        if isinstance(v, list):
            return _toml_list(v)
        return json.dumps(v)

    return "[" + ", ".join(one(v) for v in values) + "]"


def test_a_sweep_spec_that_is_not_utf8_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_bytes("name = 'réglages'\n[grid]\ncontroller.D_c = [1.0]\n".encode("latin-1"))
    assert main(["sweep", str(spec), "--dry-run"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert str(spec) in line and "not UTF-8" in line


# --- item 4: naming a robot anywhere gives that robot's own trial ------------------------------------


def _captured_configs(monkeypatch: pytest.MonkeyPatch, argv: list[str]) -> list[TrialConfig]:
    """The configs ``spacebot argv`` would run (each run is stopped at once, nothing is simulated)."""
    configs: list[TrialConfig] = []

    def capture(config: TrialConfig, *args: Any, **kwargs: Any) -> None:
        configs.append(config)
        raise SpacebotError("captured")

    monkeypatch.setattr(_run, "run_and_save", capture)
    assert main(argv) == 2
    return configs


def _companion_defaults(name: str) -> dict[str, Any]:
    return dict(robot_defaults(name))


@pytest.mark.parametrize("command", ["trial", "compare"])
def test_set_robot_runs_the_same_trial_as_the_robot_option(
    command: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    out = ["--out", str(tmp_path), "--quiet"]
    by_option = _captured_configs(monkeypatch, [command, "--robot", "orbit-ur5", *out])
    by_set = _captured_configs(monkeypatch, [command, "--set", "robot=orbit-ur5", *out])
    config_file = tmp_path / "ur5.toml"
    config_file.write_text('robot = "orbit-ur5"\n')
    by_file = _captured_configs(monkeypatch, [command, "--config", str(config_file), *out])
    assert by_set[0] == by_option[0] == by_file[0]
    defaults = _companion_defaults("orbit-ur5")
    config = by_set[0]
    assert config.controller.D_c == defaults["controller.D_c"] == 150.0  # not the paper's 5
    assert config.trajectory.duration_s == defaults["trajectory.duration_s"]
    assert config != ideal_config(robot="orbit-ur5")  # the paper's gains on the servicer: what --set ran before


def test_keys_given_with_the_robot_win_over_its_defaults(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A key set on the command line keeps its value whichever robot is named, before or after it,
    even a value that equals the paper's default."""
    out = ["--out", str(tmp_path), "--quiet"]
    (config,) = _captured_configs(
        monkeypatch,
        ["trial", "--set", "controller.D_c=5", "--set", "robot=orbit-ur5", "--set", "controller.D_q=2", *out],
    )
    assert (config.robot, config.controller.D_c, config.controller.D_q) == ("orbit-ur5", 5.0, 2.0)
    assert config.trajectory.duration_s == _companion_defaults("orbit-ur5")["trajectory.duration_s"]


def test_moving_a_config_to_another_robot_keeps_what_was_chosen() -> None:
    ur5 = with_overrides(default_config("orbit-ur5"), {"controller.D_q": 2.0, "sensors.seed": 3})
    paper = with_overrides(ur5, {"robot": "paper"})
    # the servicer's gain and path go, the paper's experiment comes, the choices made for this trial stay
    assert paper.controller.D_c == ideal_config().controller.D_c
    assert paper.trajectory == ideal_config().trajectory
    assert paper.plant == default_config("paper").plant and paper.sensors.preset == "lab"
    assert (paper.controller.D_q, paper.sensors.seed) == (2.0, 3)
    assert with_overrides(paper, {"robot": "orbit-ur5"}) == ur5  # and back
    assert with_overrides(ur5, {"controller.D_c": 7.0}).controller.D_c == 7.0  # no robot change: as given


def test_set_robot_to_an_unknown_name_lists_the_robots(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    forbid_simulation(monkeypatch)
    assert main(["trial", *SHORT, "--set", "robot=orbit-ur6", "--out", str(tmp_path)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "orbit-ur6" in line and "orbit-ur5" in line and "paper" in line


def test_a_sweep_over_robots_gives_each_robot_its_own_trial() -> None:
    spec = parse_spec(
        {
            "base": {"duration_s": 0.5, "controller": {"D_q": 1.5}},
            "grid": {"robot": ["paper", "orbit-ur5"], "sensors.seed": [0, 1]},
        }
    )
    by_robot = {(p.params["robot"], p.params["sensors.seed"]): p.config for p in spec.points()}
    assert len(by_robot) == 4
    for (robot, seed), config in by_robot.items():
        same_as_cli = with_overrides(
            default_config(robot), {"robot": robot, "duration_s": 0.5, "controller.D_q": 1.5, "sensors.seed": seed}
        )
        assert config == same_as_cli
    assert by_robot[("orbit-ur5", 0)].controller.D_c == 150.0 and by_robot[("paper", 0)].controller.D_c == 5.0
    # a key the spec sets itself wins on every robot, even when it equals the first robot's default
    pinned = parse_spec({"base": {"controller": {"D_c": 5.0}}, "grid": {"robot": ["paper", "orbit-ur5"]}})
    assert {p.config.controller.D_c for p in pinned.points()} == {5.0}


# --- item 7: a log's URDF may name meshes only inside known robot packages ---------------------------


def _with_mesh(urdf: str, filename: str) -> str:
    """``urdf`` with one more visual, a mesh named ``filename``."""
    k = urdf.index("</link>")
    return urdf[:k] + f'<visual><geometry><mesh filename="{filename}"/></geometry></visual>' + urdf[k:]


def _log_from_elsewhere(trial: Trial, urdf: str, path: Path) -> Path:
    """``trial`` saved to ``path`` as if simulated with ``urdf`` (a log made elsewhere)."""
    return dataclasses.replace(trial, meta=dataclasses.replace(trial.meta, urdf=urdf)).save(path)


@pytest.fixture(scope="module")
def short_trial() -> Trial:
    return spacebot.run_trial(ideal_config(duration_s=0.05))


@pytest.mark.parametrize(
    ("filename", "words"),
    [
        ("/etc/hostname", ["'/etc/hostname'", "not a package:// URI"]),
        ("file:///etc/hostname", ["'file:///etc/hostname'", "not a package:// URI"]),
        ("meshes/arm.stl", ["'meshes/arm.stl'", "not a package:// URI"]),
        ("package://spacebot/../../../../etc/hostname", ["leads out of the package 'spacebot'"]),
        ("package://somewhere/arm.stl", ["unknown package 'somewhere'"]),
        ("package://spacebot/no_such_mesh.stl", ["not a file of the package 'spacebot'"]),
        ("package://spacebot/paper_robot&#46;urdf", ["cannot be checked"]),
    ],
)
def test_view_refuses_a_log_whose_urdf_names_a_file_elsewhere(
    filename: str, words: list[str], short_trial: Trial, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    urdf = _with_mesh(robot_path("paper").read_text(), filename)
    log = _log_from_elsewhere(short_trial, urdf, tmp_path / "from_elsewhere.npz")
    html = tmp_path / "out.html"
    assert main(["view", str(log), "--html", str(html)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "refused" in line and all(w in line for w in words), line
    assert not html.exists()


def test_a_symbolic_link_out_of_a_package_is_refused(tmp_path: Path) -> None:
    package = tmp_path / "pkg"
    (package / "meshes").mkdir(parents=True)
    (package / "meshes" / "arm.stl").write_text("solid arm\nendsolid arm\n")
    secret = tmp_path / "secret.txt"
    secret.write_text("not a mesh")
    (package / "meshes" / "link.stl").symlink_to(secret)
    roots = {"pkg": package.resolve()}
    assert resolve_trusted_mesh("package://pkg/meshes/arm.stl", roots) == (package / "meshes" / "arm.stl").resolve()
    with pytest.raises(UntrustedMeshError, match="leads out of the package 'pkg'"):
        resolve_trusted_mesh("package://pkg/meshes/link.stl", roots)


def test_the_live_viewer_refuses_a_robot_with_local_mesh_paths() -> None:
    robot = load_robot()
    robot.urdf_text = _with_mesh(robot.urdf_text, str(URDF_DIR / "paper_robot.urdf"))
    with pytest.raises(ViewerError, match="not a package:// URI"):
        view_model_of_robot(robot)


def test_the_servicers_meshes_load_from_example_robot_data() -> None:
    """The committed servicers name every mesh package://example-robot-data/...: each is checked, found,
    and handed to Pinocchio as the absolute path of that very file."""
    text = robot_path("orbit-panda").read_text()
    checked = with_trusted_meshes(text)
    assert "package://" not in checked and text.count('filename="') == checked.count('filename="') > 10
    vm = view_model_of_robot(get_robot("orbit-panda"))
    paths = [Path(g.meshPath) for g in vm.visual_model.geometryObjects if g.meshPath.endswith(".dae")]
    assert len(paths) >= 10 and all(p.is_file() and "example-robot-data" in p.parts for p in paths)


# --- item 8: a companion file gives each joint one role ----------------------------------------------


def _companion_doc() -> dict[str, Any]:
    return dict(json.loads(robot_path("paper").with_name("paper_robot.spacebot.json").read_text()))


@pytest.mark.parametrize(
    ("change", "words"),
    [
        (
            lambda d: d["arm_joints"].__setitem__(2, "appendage_joint"),
            ["'appendage_joint'", "arm_joints", "passive_joints"],
        ),
        (lambda d: d["arm_joints"].__setitem__(2, "arm_joint1"), ["'arm_joint1'", "twice in arm_joints"]),
        (lambda d: d.__setitem__("ft_joints", ["appendage_joint", "appendage_joint"]), ["twice in ft_joints"]),
    ],
)
def test_a_joint_with_two_roles_is_refused_naming_it(change: Any, words: list[str]) -> None:
    doc = _companion_doc()
    change(doc)
    with pytest.raises(URDFError) as info:
        Companion.from_json(json.dumps(doc), "robot.spacebot.json")
    assert "robot.spacebot.json" in str(info.value) and all(w in str(info.value) for w in words), str(info.value)


def test_a_passive_joint_given_twice_is_refused() -> None:
    """JSON keeps the last of two equal keys silently: the parser refuses the second instead."""
    text = json.dumps(_companion_doc(), indent=2)
    entry = '"appendage_joint": {\n      "stiffness_nm_per_rad": 0.556,'
    assert entry in text
    doubled = text.replace(
        entry, '"appendage_joint": {"stiffness_nm_per_rad": 9.0, "damping_nms_per_rad": 0.0},\n' + entry
    )
    with pytest.raises(URDFError, match="'appendage_joint' is given twice"):
        Companion.from_json(doubled, "robot.spacebot.json")


def test_the_cli_refuses_a_robot_whose_companion_gives_a_joint_two_roles(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    forbid_simulation(monkeypatch)
    urdf = copy_robot(tmp_path)
    doc = _companion_doc()
    doc["arm_joints"][2] = "appendage_joint"
    urdf.with_name("paper_robot.spacebot.json").write_text(json.dumps(doc))
    assert main(["trial", *SHORT, "--robot", str(urdf), "--out", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "'appendage_joint'" in line and "both in arm_joints and in passive_joints" in line


def test_the_committed_companions_give_each_joint_one_role() -> None:
    for name in ("paper", "orbit-panda", "orbit-ur5"):
        companion = Companion.read(robot_path(name))
        joints = [*companion.arm_joints, *companion.appendage_joints]
        assert len(joints) == len(set(joints)) and set(companion.ft_joints) <= set(companion.appendage_joints)
