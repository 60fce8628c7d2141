"""Fingerprints of the logs that ``spacebot compare`` writes, to tell whether a change of code changed a trial.

Each log's arrays are hashed (SHA-256 over each array's name, dtype, shape and bytes, in name order), and so is
its meta without the version string. ``--write`` stores them in ``tests/data/log_hashes.json``; the default
checks the logs of this checkout against that file and lists what differs (exit status 1 if anything does).

python scripts/log_hashes.py            # run the compare commands, check against the stored fingerprints
python scripts/log_hashes.py --write    # after a change meant to change the logs: store the new ones
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

STORED = Path(__file__).resolve().parent.parent / "tests" / "data" / "log_hashes.json"
"""Where the fingerprints of the logs live."""

COMMANDS: dict[str, tuple[str, ...]] = {
    "compare": (),
    "compare-ideal": ("--ideal",),
    "compare-controllers": ("--controllers", "rigid,simultaneous,suppression,shaped,reactionless"),
    "compare-orbit-panda": ("--robot", "orbit-panda"),
}
"""Each ``spacebot compare`` run, by the name its logs are stored under, and its options."""

VOLATILE_META = ("spacebot_version",)
"""Meta fields that name the build rather than the trial: left out of the fingerprint."""


def log_fingerprint(path: Path) -> dict[str, str]:
    """The SHA-256 of a log's arrays and of its meta (without :data:`VOLATILE_META`)."""
    with np.load(path, allow_pickle=False) as log:
        arrays = hashlib.sha256()
        for name in sorted(log.files):
            if name == "meta":
                continue
            value = np.ascontiguousarray(log[name])
            arrays.update(f"{name}:{value.dtype.str}:{value.shape}".encode())
            arrays.update(value.tobytes())
        meta = json.loads(str(log["meta"]))
    for key in VOLATILE_META:
        meta.pop(key, None)
    meta_hash = hashlib.sha256(json.dumps(meta, sort_keys=True).encode()).hexdigest()
    return {"arrays": arrays.hexdigest(), "meta": meta_hash}


def run_commands(folder: Path, names: Sequence[str]) -> dict[str, dict[str, dict[str, str]]]:
    """Run each named compare into ``folder/<name>``; the fingerprint of every log it wrote."""
    result: dict[str, dict[str, dict[str, str]]] = {}
    for name in names:
        out = folder / name
        command = [sys.executable, "-m", "spacebot", "compare", *COMMANDS[name], "--quiet", "--out", str(out)]
        print(f"spacebot compare {' '.join(COMMANDS[name])}".rstrip(), flush=True)
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
        result[name] = {log.name: log_fingerprint(log) for log in sorted(out.glob("*.npz"))}
    return result


def differences(stored: dict, measured: dict) -> list[str]:
    """One line per log (or part of one) whose fingerprint differs from the stored one."""
    lines = []
    for command, logs in measured.items():
        before = stored.get(command, {})
        for log in sorted(set(logs) | set(before)):
            for part in ("arrays", "meta"):
                old, new = before.get(log, {}).get(part), logs.get(log, {}).get(part)
                if old != new:
                    lines.append(f"{command}/{log}: the {part} differ ({old and old[:12]} -> {new and new[:12]})")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help=f"store the fingerprints in {STORED.name}")
    parser.add_argument("--only", choices=sorted(COMMANDS), action="append", help="run only this command (repeatable)")
    args = parser.parse_args(argv)
    names = args.only or list(COMMANDS)
    with tempfile.TemporaryDirectory() as folder:
        measured = run_commands(Path(folder), names)
    if args.write:
        stored = json.loads(STORED.read_text()) if STORED.exists() else {}
        STORED.parent.mkdir(parents=True, exist_ok=True)
        STORED.write_text(json.dumps({**stored, **measured}, indent=1, sort_keys=True) + "\n")
        print(f"wrote {STORED}")
        return 0
    lines = differences(json.loads(STORED.read_text()), measured)
    print("\n".join(lines) if lines else f"every log matches {STORED.name}")
    return 1 if lines else 0


if __name__ == "__main__":
    raise SystemExit(main())
