"""Every log of the compare commands is bit-identical to the stored one: a change of structure changes no trial.

The fingerprints live in tests/data/log_hashes.json; ``python scripts/log_hashes.py --write`` stores new ones
after a change that is meant to change the logs (say why in its commit).
"""

from __future__ import annotations

import json

import pytest

from tests.conftest import load_script, require_compiled

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("command", ["compare", "compare-ideal", "compare-controllers", "compare-orbit-panda"])
def test_logs_match_the_stored_fingerprints(command: str, tmp_path) -> None:
    require_compiled()
    log_hashes = load_script("log_hashes")
    stored = json.loads(log_hashes.STORED.read_text())
    measured = log_hashes.run_commands(tmp_path, [command])
    assert set(measured[command]) == set(stored[command]), "a different set of logs"
    assert log_hashes.differences(stored, measured) == []


def test_a_changed_array_changes_the_fingerprint(tmp_path) -> None:
    """The fingerprint sees one bit of one array, and ignores the version string."""
    import numpy as np

    log_hashes = load_script("log_hashes")
    meta = json.dumps({"config": {"a": 1}, "spacebot_version": "1"})
    np.savez(tmp_path / "a.npz", t=np.arange(3.0), meta=meta)
    np.savez(tmp_path / "b.npz", t=np.arange(3.0) + np.array([0.0, 0.0, 2.0**-50]), meta=meta)
    np.savez(tmp_path / "c.npz", t=np.arange(3.0), meta=meta.replace('"1"', '"2"'))
    a, b, c = (log_hashes.log_fingerprint(tmp_path / f"{x}.npz") for x in "abc")
    assert a["arrays"] != b["arrays"] and a["meta"] == b["meta"]
    assert a == c
