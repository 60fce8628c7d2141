"""The notebooks in ``notebooks/`` are committed with their outputs cleared and run top to bottom.

They execute with nbclient in a kernel of this interpreter (a kernelspec written to a temporary
folder first on JUPYTER_PATH, so an unrelated ``python3`` kernel installed elsewhere is not used),
with ``SPACEBOT_HEADLESS=1``: no live viewer, no wall-clock pacing, shorter sweeps.
"""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))
KERNEL = "spacebot-test"


def test_the_four_notebooks_exist() -> None:
    assert [p.stem for p in NOTEBOOKS] == ["01_model", "02_fig9", "03_gains", "04_orbit"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_committed_without_outputs(path: Path) -> None:
    book = nbformat.read(path, as_version=4)
    nbformat.validate(book)
    for cell in book.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"{path.name}: clear the outputs"


@pytest.fixture(scope="module")
def kernel(tmp_path_factory: pytest.TempPathFactory) -> str:
    from ipykernel.kernelspec import write_kernel_spec

    root = tmp_path_factory.mktemp("jupyter")
    write_kernel_spec(root / "kernels" / KERNEL, overrides={"display_name": "spacebot tests"})
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("JUPYTER_PATH", str(root))
        mp.setenv("SPACEBOT_HEADLESS", "1")
        yield KERNEL


def run(path: Path, kernel: str) -> str:
    """Execute a notebook; return all its text output."""
    from nbclient import NotebookClient

    book = nbformat.read(path, as_version=4)
    NotebookClient(book, timeout=600, kernel_name=kernel, resources={"metadata": {"path": str(path.parent)}}).execute()
    texts = []
    for cell in book.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "stream":
                texts.append(out["text"])
            elif "data" in out:
                texts.append(out["data"].get("text/plain", ""))
                texts.append(re.sub(r"<[^>]+>", " ", out["data"].get("text/html", "")))
    return "\n".join(texts)


def test_01_model(kernel: str) -> None:
    text = run(NOTEBOOKS[0], kernel)
    assert "arm_joint3" in text and "Table I" in text
    assert re.search(r"K_f from eq\. \(3\)\s+0\.5560", text)
    assert re.search(r"γ along \(ii\) simultaneous\s+[\d.e-]+ … \d\.\d{3}", text)
    assert re.search(r"best γ over this map: \d\.\d{3} … \d\.\d{3}", text)


def test_02_fig9(kernel: str) -> None:
    text = run(NOTEBOOKS[1], kernel)
    assert "(ii)/(i)" in text and "residual_tip_rms" in text
    assert re.search(r"tip_vibration_halved\s+(True|False)", text)


def test_03_gains(kernel: str) -> None:
    text = run(NOTEBOOKS[2], kernel)
    assert "controller.D_c" in text and "servo.time_constant_s" in text
    assert re.search(r"measured ζ within \d+\.\d % of eq\. \(15\)", text)


def test_04_orbit(kernel: str) -> None:
    text = run(NOTEBOOKS[3], kernel)
    assert "residual_tip_rms" in text and "(ii)/(i)" in text
    assert re.search(r"residual vibration \(ii\)/\(i\) in 3-D: \d+\.\d{3}", text)
    fits = re.findall(r"^\s*(\d)\s+(\d)\s+([\d.]+)\s+([\d.]+)\s+([+-][\d.e+-]+)$", text, re.MULTILINE)
    assert len(fits) == 6 and all(abs(float(err)) < 0.01 for *_, err in fits)  # within 1 % of the beam
    assert re.search(r"observer / eq\. \(19\): rate error [\d.]+, residual vibration [\d.]+", text)
    assert re.search(r"orbit-panda\s+stiffness \+20%", text)
