"""Writes results/README.md: the command, the date, the machine, the versions, the step times,
what was skipped, and the headline lines of the tables. Called by run.sh at the end with
(total seconds, "step=seconds ...", missing pip packages, failed scripts, path of the CLI)."""
from __future__ import annotations

import datetime
import os
import platform
import subprocess
import sys
from importlib import metadata

from common import RESULTS, ROOT


def cpu_model() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def mem_total() -> str:
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                return f"{int(line.split()[1]) / 1024 / 1024:.1f} GiB"
    except OSError:
        pass
    return "unknown"


def run(cmd) -> str:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=30).stdout.strip()
    except Exception as e:  # a missing tool is reported, not fatal
        return f"unavailable ({type(e).__name__})"


def version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def headline(fname: str, starts: tuple[str, ...]) -> list[str]:
    p = RESULTS / fname
    if not p.is_file():
        return [f"- {fname}: not produced"]
    return [f"- {fname}: {l.strip()}" for l in p.read_text().splitlines() if l.startswith(starts)]


def main() -> None:
    total, steps, missing, failed, cli = (sys.argv[1:] + [""] * 5)[:5]
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    pkgs = ["delmesh", "maturin", "numpy", "scipy", "matplotlib", "pymeshlab", "fast-simplification",
            "libigl", "robust-laplacian", "potpourri3d"]
    out = [
        "# Paper reproduction: results", "",
        "Regenerate everything here with one command from the repository root:", "",
        "```sh", "bash bench/paper/run.sh", "```", "",
        f"Last run: {now}, commit `{run(['git', 'rev-parse', '--short', 'HEAD'])}`"
        f"{' (uncommitted changes)' if run(['git', 'status', '--porcelain', '--', 'crates', 'bench/paper/*.py', 'bench/paper/run.sh']) else ''}, "
        f"total {total} s.", "",
        "## Machine", "",
        f"- CPU: {cpu_model()}, {os.cpu_count()} logical cores (shared with other jobs while this ran)",
        f"- memory: {mem_total()}; OS: {platform.platform()}",
        f"- Python {platform.python_version()}; {run(['rustc', '--version'])}",
        f"- delmesh CLI: {run([cli, '--version']) if cli else 'unknown'}",
        "- Python packages: " + ", ".join(f"{p} {version(p)}" for p in pkgs), "",
        "## Step times (s)", "", " ".join(f"`{s}`" for s in steps.split()) or "-", "",
        "## Skipped or failed", "",
        f"- pip packages that did not install: {missing or 'none'}",
        f"- scripts that failed: {failed or 'none'}",
        "- SKIP lines of the run (missing meshes, open meshes left out of Table 1, ...): see `run.log`", "",
        "## Headlines", "",
    ]
    out += headline("table1.md", ("Ours has",))
    out += headline("heat_error.md", ("Construction lowers", "Goal"))
    out += [
        "", "## Files", "",
        "| file | paper | what |", "|---|---|---|",
        "| `table1.md`, `table1.csv` | Table 1 | closed shared meshes simplified to 50%: ours vs QEM (pymeshlab, fast-simplification); the paper's own numbers in a separate table |",
        "| `fig8_delta.png`, `fig8_delta.csv` | Figure 8 | construction: output vertices and r against delta, rounded_cube.stl and bunny.off |",
        "| `fig9_heat.png`, `heat_error.md`, `heat_error.csv` | Figures 9, 11c | heat-distance isolines before / after construction; geodesic error of cotan, intrinsic Delaunay and cotan-after-construction against exact geodesics |",
        "| `fig10_bumpy.png`, `fig10_bumpy.csv` | Figure 10 | bumpy.off simplified to 80%, 40%, 20% |",
        "| `fig11_trace.png`, `fig11_trace.csv` | Figure 11a | vertices and NLD edges per iteration of the hybrid simplification to 30% |",
        "| `run.log` | | the run's output, with every SKIP line |",
    ]
    (RESULTS / "README.md").write_text("\n".join(out) + "\n")
    print("wrote results/README.md")


if __name__ == "__main__":
    main()
