"""The notebooks in ``notebooks/`` are committed with their outputs cleared and run top to bottom.

They execute with nbclient in a kernel of this interpreter (a kernelspec written to a temporary
folder first on JUPYTER_PATH, so an unrelated ``python3`` kernel installed elsewhere is not used),
with ``SPACEBOT_HEADLESS=1``: no live viewer, no wall-clock pacing, shorter sweeps.
"""

from __future__ import annotations

import base64
import math
import re
import struct
from pathlib import Path

import nbformat
import numpy as np
import pytest

from tests.conftest import ROOT

pytestmark = [pytest.mark.notebook, pytest.mark.slow]

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
KERNEL = "spacebot-test"


def test_the_five_notebooks_exist() -> None:
    assert [p.stem for p in NOTEBOOKS] == ["01_model", "02_fig9", "03_gains", "04_orbit", "05_baselines"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_committed_without_outputs(path: Path) -> None:
    book = nbformat.read(path, as_version=4)
    nbformat.validate(book)
    for cell in book.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"{path.name}: clear the outputs"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_text_holds_no_control_characters(path: Path) -> None:
    """A LaTeX command written through a Python string loses its backslash (\\frac → form feed + "rac",
    \\tau → tab + "au", \\nabla → newline + "abla"): the page then shows broken maths."""
    book = nbformat.read(path, as_version=4)
    for i, cell in enumerate(book.cells):
        assert not re.search(r"[\f\t\b\v\r]", cell.source), f"{path.name} cell {i}: a control character in its text"
        assert "\nabla" not in cell.source, f"{path.name} cell {i}: a LaTeX \\nabla lost its backslash"


@pytest.fixture(scope="module")
def kernel(tmp_path_factory: pytest.TempPathFactory) -> str:
    from ipykernel.kernelspec import write_kernel_spec

    root = tmp_path_factory.mktemp("jupyter")
    write_kernel_spec(root / "kernels" / KERNEL, overrides={"display_name": "spacebot tests"})
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("JUPYTER_PATH", str(root))
        mp.setenv("SPACEBOT_HEADLESS", "1")
        yield KERNEL


FIGURE_CALL = re.compile(r"\bFigure\(|\bfig9(?:_3d)?\(|\w_figure\(|\bImage\(")
"""A call that makes a figure (matplotlib's ``Figure``, ``fig9``, ``gain_map_figure``, ...) or an image to show."""
IMAGE_TYPES = ("image/png", "image/svg+xml")


def images(cell: nbformat.NotebookNode) -> list[str]:
    """The images an executed code cell displays (base64 PNG or SVG text)."""
    shown = [out["data"] for out in cell.get("outputs", []) if "data" in out]
    return [data[kind] for data in shown for kind in IMAGE_TYPES if kind in data]


def check_figures_shown(path: Path, book: nbformat.NotebookNode) -> None:
    """Every code cell that builds a figure displays it as an image (a figure left as the cell's value, or
    ``display(fig)``; not one silenced by a trailing ``;``), and a notebook that plots shows at least one image."""
    code = [cell for cell in book.cells if cell.cell_type == "code"]
    silent = [cell.id for cell in code if FIGURE_CALL.search(cell.source) and not images(cell)]
    assert not silent, f"{path.name}: cells {silent} build a figure but display no image"
    if any("matplotlib" in cell.source for cell in code):
        assert any(images(cell) for cell in code), f"{path.name} plots but shows no image"


def run(path: Path, kernel: str) -> str:
    """Execute a notebook (:func:`execute`, which checks its figures); return all its text output."""
    return text_of(execute(path, kernel))


def execute(path: Path, kernel: str) -> nbformat.NotebookNode:
    """The notebook at ``path``, executed top to bottom, its figures checked (:func:`check_figures_shown`)."""
    from nbclient import NotebookClient

    book = nbformat.read(path, as_version=4)
    NotebookClient(book, timeout=600, kernel_name=kernel, resources={"metadata": {"path": str(path.parent)}}).execute()
    check_figures_shown(path, book)
    return book


def text_of(book: nbformat.NotebookNode) -> str:
    """All the text output of an executed notebook."""
    texts = []
    for cell in book.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "stream":
                texts.append(out["text"])
            elif "data" in out:
                texts.append(out["data"].get("text/plain", ""))
                texts.append(re.sub(r"<[^>]+>", " ", out["data"].get("text/html", "")))
    return "\n".join(texts)


def numbers(pattern: str, text: str) -> list[float]:
    """The groups of the one match of ``pattern`` in ``text``, as floats (fails if the notebook did not print it)."""
    found = re.findall(pattern, text, re.MULTILINE)
    assert len(found) == 1, f"expected one line matching {pattern!r}, found {len(found)}"
    groups = found[0] if isinstance(found[0], tuple) else (found[0],)
    return [float(g) for g in groups]


NUMBER = r"([-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)"


def test_01_model(kernel: str) -> None:
    text = run(NOTEBOOKS[0], kernel)
    assert "arm_joint3" in text and "Table I" in text
    # eq. (3) gives K_f of Table I back, and makes the virtual joint's frequency (2) the beam's (1)
    (K_f,) = numbers(rf"K_f from eq\. \(3\)\s+{NUMBER} N m/rad", text)
    assert K_f == pytest.approx(0.556, abs=1e-4)
    (f_b,) = numbers(rf"f_b, Rayleigh eq\. \(1\)\s+{NUMBER} Hz", text)
    (f_j,) = numbers(rf"f_j, virtual joint eq\. \(2\)\s+{NUMBER} Hz", text)
    assert f_b == f_j and 0.5 < f_b < 1.0
    (rayleigh_vs_fe,) = numbers(rf"Rayleigh vs FE, mode 1\s+{NUMBER} %", text)
    assert abs(rayleigh_vs_fe) < 1.0
    # freeing the base lowers the appendage's inertia (Ĥ_f < I_f), so its mode is faster than the fixed-base one
    H_f, I_f = numbers(rf"Ĥ_f = {NUMBER} kg m² against I_f = {NUMBER} kg m²", text)
    f_free, f_fixed = numbers(rf"the free-floating mode is {NUMBER} Hz, the fixed-base one {NUMBER} Hz", text)
    assert H_f < I_f and f_fixed == f_j and f_free > f_fixed
    assert f_free == pytest.approx(math.sqrt(K_f / H_f) / (2 * math.pi), rel=1e-3)
    rows = re.findall(rf"^(?:φ1|φ2|φ3|φ_f)\s+{NUMBER}\s+{NUMBER}\s+{NUMBER}\s+{NUMBER}\s*$", text, re.MULTILINE)
    H_hat = np.array(rows, dtype=float)
    assert H_hat.shape == (4, 4) and H_hat[3, 3] == H_f
    np.testing.assert_allclose(H_hat, H_hat.T, atol=1e-5)  # eq. (7): symmetric (to the printed digits)
    assert np.linalg.eigvalsh(H_hat).min() > 0  # and positive definite
    # γ is a ratio of traces in [0, 1]; the paths sit in a valley of it, (ii) passes near γ = 0
    paths = {kind: numbers(rf"γ along \({label}\) {kind}\s+{NUMBER} … {NUMBER}", text)
             for kind, label in (("rigid", "i"), ("simultaneous", "ii"))}  # fmt: skip
    assert all(0.0 <= lo <= hi <= 1.0 for lo, hi in paths.values())
    assert paths["simultaneous"][0] < 0.01
    best_lo, best_hi = numbers(rf"best γ over this map: {NUMBER} … {NUMBER}", text)
    assert 0.0 <= best_lo <= best_hi <= 1.0
    assert best_hi > 3 * max(hi for _, hi in paths.values())  # other self-motions have several times more


CLAIMS = (
    "velocity_error_during_smaller",
    "velocity_error_after_smaller",
    "position_error_during_smaller",
    "position_oscillation_after_smaller",
    "arm_keeps_moving_after_t_f",
    "end_point_holds_goal_after_t_f",
    "tip_vibration_halved",
    "base_attitude_oscillation_halved",
)


def test_02_fig9(kernel: str) -> None:
    book = execute(NOTEBOOKS[1], kernel)
    # Fig. 9 is shown, for each experiment: a PNG of the six panels (12 x 10 in)
    shown = [images(cell) for cell in book.cells if cell.cell_type == "code" and "fig9(" in cell.source]
    assert len(shown) == 2 and all(len(found) == 1 for found in shown), shown
    for (png,) in shown:
        data = base64.b64decode(png)
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        width, height = struct.unpack(">II", data[16:24])
        assert width > 600 and 1.0 < width / height < 1.4, (width, height)
    text = text_of(book)
    assert "(ii)/(i)" in text and "residual_tip_rms" in text
    # both experiments, each named by its plant: the paper's (beam, lagging servo, lab sensors) and the idealised
    assert "plant: beam (N = " in text and "plant: the control model (1 virtual joint), servo ideal" in text
    # the table that ends the notebook: every claim for both; in the idealised case every claim holds
    rows = re.findall(r"^(\w+)\s+(True|False|None)\s+(True|False|None)$", text, re.MULTILINE)
    table = {name: (paper, ideal) for name, paper, ideal in rows}
    assert set(table) == set(CLAIMS) and all(ideal == "True" for _, ideal in table.values()), table
    error, amplitude, delay_ms = numbers(
        rf"estimator RMS error {NUMBER} rad/s against an RMS φ̇_f of {NUMBER} rad/s; delay {NUMBER} ms", text
    )
    assert error < 0.5 * amplitude and 0 < delay_ms < 200  # eq. (19) follows φ̇_f, with the filter's lag
    # zero gravity and no external force: every trial conserves momentum, on either plant (the paper's
    # experiment first: the beam's stiff chain behind the 20 Hz velocity loop drifts by 2e-7 kg m/s over
    # 10 s, RK4's truncation error, which falls 18x per halving of the step)
    rows = re.findall(rf"^momentum_drift_(?:linear|angular) \[kg m²?/s\]\s+{NUMBER}\s+{NUMBER}", text, re.MULTILINE)
    drifts = [float(v) for row in rows for v in row]
    assert len(drifts) == 8 and max(drifts[:4]) < 1e-6 and max(drifts[4:]) < 1e-9, drifts


def test_03_gains(kernel: str) -> None:
    text = run(NOTEBOOKS[2], kernel)
    assert "controller.D_c" in text and "servo.time_constant_s" in text
    (worst_percent,) = numbers(r"measured ζ within (\d+\.\d) % of eq\. \(15\)", text)
    assert worst_percent < 5.0  # eq. (15) predicts the damping that eq. (14) puts on the appendage
    gains, tips = (re.findall(r"[\d.e+-]+", part) for part in
                   re.findall(r"^residual tip RMS over D_c = (.*): (.*) mm$", text, re.MULTILINE)[0])  # fmt: skip
    assert [float(g) for g in gains] == [0.0, 2.0, 5.0]
    # the paper's D_c = 5 leaves the least residual vibration; a weak gain need not beat none (6 s trials,
    # whose last 3 s start at t_f: D_c = 2 leaves more than 0 on the 5 cm shoulder standoff)
    assert float(tips[-1]) < min(float(t) for t in tips[:-1])
    lags, errors = (re.findall(r"[\d.e+-]+", part) for part in
                    re.findall(r"^max end-point error over the servo lag = (.*) s: (.*) mm$", text, re.MULTILINE)[0])  # fmt: skip
    assert [float(t) for t in lags] == [0.005, 0.1] and float(errors[1]) > 2 * float(errors[0])  # a slower servo
    ratios = {ref: [float(r) for r in values.split(", ")] for ref, values in
              re.findall(r"^tip ratio over T = .* ms, (\w+) reference: (.*)$", text, re.MULTILINE)}  # fmt: skip
    assert set(ratios) == {"measured", "command"}
    assert ratios["command"][-1] < 0.5 * ratios["measured"][-1]  # eq. (17) on the command survives the lag
    # the gain map's targets (one noise seed under test): with the authority null space every cell
    # keeps (ii)/(i) <= 0.3, γ after t_f >= 0.005 and the end point within 1 mm of the goal
    tip, gamma, goal = numbers(
        rf"^authority, D_c in .*:\n.*tip_ratio_in_every_cell\s+worst {NUMBER} .*\n"
        rf".*gamma_after_t_f_above_floor\s+smallest {NUMBER} .*\n.*goal_within_1_mm_after_t_f\s+worst {NUMBER} mm",
        text,
    )
    assert tip <= 0.3 and gamma >= 0.005 and goal <= 1.0
    # under ±20 % model error, without (K_p = 0) and with the end-point position feedback (K_p = 4 /s)
    model_error = {
        gain: numbers(
            rf"^paper, authority{gain}:\n.*tip_ratio_in_every_case\s+worst {NUMBER} .*\n"
            rf".*gamma_after_t_f_above_floor\s+smallest {NUMBER} .*\n"
            rf".*goal_within_1_mm_after_t_f\s+worst {NUMBER} mm .*\n.*no_penetration\s+collision-free$",
            text,
        )
        for gain in ("", ", K_p = 4/s")
    }
    assert all(tip <= 0.3 and gamma >= 0.005 for tip, gamma, _ in model_error.values())
    # eq. (18) resolves ẋ_e^d open loop through the wrong model: 4-9 mm off the goal; fed back, the error decays as
    # exp(-K_p t) and most of it is gone by t_f: within 1 mm of the goal in every case
    open_loop, fed_back = model_error[""][2], model_error[", K_p = 4/s"][2]
    assert open_loop > 2.0 and fed_back <= 1.0 and fed_back < 0.25 * open_loop


def test_04_orbit(kernel: str) -> None:
    text = run(NOTEBOOKS[3], kernel)
    assert "residual_tip_rms" in text and "(ii)/(i)" in text
    assert re.search(
        r"^plant: 22 coordinates \(free-flyer 7, arm 7, panel joints 8\); model: panel joints 2", text, re.M
    )
    (ratio,) = numbers(rf"residual vibration \(ii\)/\(i\) in 3-D: {NUMBER}", text)
    assert ratio < 0.3  # claim (b) in 3-D on the truth plant: the Panda's one redundant DoF damps the panels
    (least,) = numbers(rf"^least damping ratio over the trial: {NUMBER} ", text)
    assert least > 0.0  # every closed-loop mode decays
    fits = re.findall(r"^\s*(\d)\s+(\d)\s+([\d.]+)\s+([\d.]+)\s+([+-][\d.e+-]+)$", text, re.MULTILINE)
    assert [(int(n), int(k)) for n, k, *_ in fits] == [(n, k) for n in range(1, 5) for k in range(1, n + 1)]
    assert all(abs(float(err)) < 1e-6 for *_, err in fits)  # each chain has the beam's first N modes
    assert len({target for _, k, target, *_ in fits if k == "1"}) == 1  # the same beam for every N
    # the position task: the reaction null space leaves the panels nearly still during the move
    (during,) = numbers(rf"^reactionless/rigid, tip RMS during the move: {NUMBER}$", text)
    assert during < 0.3
    # eq. (19)'s filter lags the true rate, the model-based observer does not; delays within the 200 ms searched
    rows = re.findall(rf"^\s*(lab|servicer)\s+(eq19|observer)\s+{NUMBER}\s+{NUMBER}\s+{NUMBER}$", text, re.MULTILINE)
    delay = {(sensors, kind): float(d) for sensors, kind, _, d, _ in rows}
    assert len(delay) == 4 and all(0 <= d <= 200 for d in delay.values())
    assert all(delay[s, "observer"] < delay[s, "eq19"] for s in ("lab", "servicer"))
    for sensors in ("lab", "servicer"):
        rate, vibration, _ = numbers(
            rf"^{sensors}: observer / eq\. \(19\): rate error {NUMBER}, residual vibration {NUMBER}; "
            rf"\(ii\) / \(i\) with eq\. \(19\) {NUMBER}$",
            text,
        )
        assert rate > 0 and vibration > 0
    (*_, servicer_ratio) = numbers(r"^servicer: .* with eq\. \(19\) ([\d.]+)$", text)
    assert servicer_ratio < 1.0  # with flight-grade sensors (ii) suppresses the panels' vibration
    # robustness: a ±20 % K_f error leaves (i) unchanged (eq. 25 has no K_f) and (ii) still below (i)
    cases = re.findall(
        rf"^orbit-panda\s+paper\s+(nominal|stiffness [+-]20%)\s+{NUMBER}\s+{NUMBER}\s+{NUMBER}", text, re.MULTILINE
    )
    assert [c[0] for c in cases] == ["nominal", "stiffness -20%", "stiffness +20%"]
    assert len({rigid for _, rigid, _, _ in cases}) == 1
    assert all(float(r) < 1.0 for *_, r in cases)


def test_05_baselines(kernel: str) -> None:
    text = run(NOTEBOOKS[4], kernel)
    (listed,) = re.findall(r"^controllers: (.*)$", text, re.MULTILINE)
    kinds = listed.split(", ")
    assert kinds[:2] == ["rigid", "simultaneous"]  # the paper's pair, then the baselines this build has
    assert "claims of Sec. IV.D" in text and "controllers.png" in text
    n_duration, n_error = numbers(r"^t_f sweep: (\d+) trials; model-error sweep: (\d+) trials$", text)
    assert (n_duration, n_error) == (3 * len(kinds), 9 * len(kinds))  # every controller at every grid point
    # claim (b) on the default experiment at the paper's t_f: (ii) leaves at most 0.3 of (i)'s residual vibration
    (ratio,) = numbers(rf"^residual vibration \(ii\)/\(i\) at t_f = 3 s: {NUMBER}$", text)
    assert 0 < ratio < 0.3
    # a slower quintic move asks lower joint rates of the rigid law (its feedforward peaks at 1.875 x_f / t_f)
    (rates,) = re.findall(r"^peak joint rate by t_f, rigid: (.*)$", text, re.MULTILINE)
    peaks = [float(v) for v in rates.split(", ")]
    assert peaks == sorted(peaks, reverse=True) and peaks[0] > 3 * peaks[-1], peaks
    # eq. (25) reads neither K_f nor the estimator of eq. (19): the rigid law's trials do not see the K_f error
    (spread,) = numbers(
        rf"^rigid law: residual vibration spread over the K_f error at fixed inertia error: {NUMBER} m$", text
    )
    assert spread == 0.0
    for line in re.findall(r"^least .* -> (.*)$", text, re.MULTILINE):  # each winner is one of the controllers
        assert {w.split(" (")[0].split(": ")[-1] for w in line.split(", ")} <= set(kinds), line
