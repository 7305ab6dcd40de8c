"""Shared helpers for the paper reproduction scripts (bench/paper/*.py).

Every script is run by bench/paper/run.sh from the repository root with bench/.venv's python.
Optional bench dependencies are imported through `optional()`, which prints a visible SKIP line
when one is missing instead of failing silently.
"""
from __future__ import annotations

import csv
import importlib
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "bench" / "paper" / "results"


def shared_meshes() -> Path | None:
    """../shared/meshes relative to the repo root, falling back to /work/shared/meshes."""
    for p in (ROOT.parent / "shared" / "meshes", Path("/work/shared/meshes")):
        if p.is_dir():
            return p
    return None


def shared_mesh(name: str) -> Path | None:
    d = shared_meshes()
    if d is None or not (d / name).is_file():
        skip(f"shared mesh {name} absent (looked in ../shared/meshes and /work/shared/meshes)")
        return None
    return d / name


def all_shared_meshes() -> list[Path]:
    d = shared_meshes()
    if d is None:
        skip("../shared/meshes absent: no shared meshes")
        return []
    return sorted(p for p in d.iterdir() if p.suffix.lower() in (".off", ".obj", ".ply", ".stl"))


def skip(msg: str) -> None:
    print(f"SKIP: {msg}", flush=True)


def optional(module: str):
    """Imports a bench-only dependency, or prints SKIP and returns None."""
    try:
        return importlib.import_module(module)
    except Exception as e:  # ImportError, or a broken binary wheel
        skip(f"python module {module} unavailable ({type(e).__name__}: {e})")
        return None


class Timer:
    def __enter__(self):
        self.t0 = time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.s = time.perf_counter() - self.t0


def write_csv(path: Path, rows: list[dict]) -> None:
    if not rows:
        return
    keys = list(rows[0].keys())
    for r in rows[1:]:
        for k in r:
            if k not in keys:
                keys.append(k)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow(r)


def fmt(x, digits: int = 4) -> str:
    """Numbers for markdown tables: None -> '-', floats with `digits` significant digits."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if x != x:
            return "nan"
        if x == 0:
            return "0"
        if abs(x) >= 1e5 or abs(x) < 1e-4:
            return f"{x:.{digits - 1}e}"
        return f"{x:.{digits}g}"
    return str(x)


def log(msg: str) -> None:
    print(msg, flush=True)
    sys.stdout.flush()
