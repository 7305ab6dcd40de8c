"""Benchmark: read + inspect with `delmesh inspect --json` against trimesh + numpy computing the
same metrics, whole processes, alternating runs, medians and per-pair ratios.

Run from the repository root with `bash bench/core/run.sh` (it builds, installs the peers into
bench/.venv and writes bench/core/results.md)."""

import json
import pathlib
import platform
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared" / "meshes"
OUT = ROOT / "bench" / "out"
DELMESH = ROOT / "target" / "release" / "delmesh"
RUNS = 5


def timed(cmd):
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed: {proc.stderr.strip()}")
    return elapsed, json.loads(proc.stdout)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    meshes = []
    for name in ["camelhead.off", "cheburashka.off", "fandisk.off", "elephant.obj"]:
        if (SHARED / name).exists():
            meshes.append(SHARED / name)
        else:
            print(f"SKIP: {SHARED / name} absent")
    for ext in ["ply", "off"]:
        path = OUT / f"perturbed-icosphere-1m.{ext}"
        if not path.exists():
            subprocess.run([DELMESH, "generate", "perturbed-icosphere", "--faces", "1000000",
                            "-o", path], check=True)
        meshes.append(path)
    peer = [sys.executable, ROOT / "bench" / "core" / "trimesh_inspect.py"]
    rows = []
    for path in meshes:
        ours, theirs, ratios = [], [], []
        for _ in range(RUNS + 1):  # the first pair warms the caches and is not counted
            t_ours, m_ours = timed([DELMESH, "inspect", "--json", path])
            t_theirs, m_theirs = timed(peer + [path])
            ours.append(t_ours); theirs.append(t_theirs); ratios.append(t_ours / t_theirs)
        ours, theirs, ratios = ours[1:], theirs[1:], ratios[1:]
        agree = (m_ours["nld_edges"] == m_theirs["nld_edges"]
                 and abs(m_ours["area"] - m_theirs["area"]) <= 1e-9 * m_theirs["area"])
        rows.append((path.name, m_ours["faces"], statistics.median(ours),
                     statistics.median(theirs), statistics.median(ratios), agree))
        print(rows[-1], flush=True)
    lines = [
        "# read + inspect: delmesh against trimesh + numpy",
        "",
        "Command: `bash bench/core/run.sh` (from the repository root).",
        f"Machine: {platform.machine()}, {platform.processor() or 'unknown cpu'}, "
        f"Python {platform.python_version()}; whole-process wall time, median of {RUNS} "
        "alternating runs after one warm-up pair; ratio = median of per-pair ratios.",
        "The peer is `trimesh.load(..., process=True)` plus the same metrics in numpy "
        "(bench/core/trimesh_inspect.py); its time includes Python start-up and imports, as a "
        "user running it would see.",
        "",
        "| mesh | faces | delmesh (s) | trimesh+numpy (s) | ratio | NLD and area agree |",
        "|---|---|---|---|---|---|",
    ]
    for name, faces, a, b, r, agree in rows:
        lines.append(f"| {name} | {faces} | {a:.3f} | {b:.3f} | {r:.2f} | {'yes' if agree else 'NO'} |")
    (ROOT / "bench" / "core" / "results.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
