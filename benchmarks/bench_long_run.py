"""Long runs: peak memory against run length, and a long run killed and resumed (issue 15;
not a test).

``rss``: ``planetflex run INPUT --model rm --revolutions N --no-plots --json`` for each N
(interleaved, ``--repeat`` times) on the committed input: peak resident memory of the
process (``os.wait4``), wall time, results size, restart files written. The samples stream
to ``results.partial/`` and are joined chunk by chunk; the summary reads the results file
lazily (dask), so the peak should not grow with N.

``kill``: a run of ``--revolutions N`` (or ``--history S``: S seconds of a synthetic
torque history, ``loads.profile = "file"``; 600 s is about 125 revolutions) is killed with
SIGKILL once its restart file is past ``--kill-at`` of the run, then ``planetflex resume``
finishes it: wall time and peak memory of both parts and the restart file's size.

Usage: ``python benchmarks/bench_long_run.py rss --revolutions 1 20 [--repeat 2]``,
``python benchmarks/bench_long_run.py kill --history 600 --kill-at 0.5``; ``--save NAME``
writes benchmarks/results/NAME.json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from common import INPUT, emit, load, machine

EXE = str(Path(sys.executable).with_name("planetflex"))


def _wait(proc: subprocess.Popen[str]) -> tuple[int, float]:
    """Exit code and peak RSS [MB] of ``proc`` (NaN if ``poll`` already reaped it)."""
    if proc.returncode is not None:
        return proc.returncode, float("nan")
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, usage.ru_maxrss / 1024.0


def _size(folder: Path) -> float:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) / 1e6


#: output.every of the runs (``--every``; the committed input has 10)
EVERY = {"every": 10}


def step_input(base: Path, step: str = "compiled") -> Path:
    """The committed input with ``solver.step`` set (``auto`` would compile the step only
    for runs of 200,000 steps or more: runs of different lengths would then differ in what
    they hold in memory, the compiled code among it)."""
    text = INPUT.read_text()
    assert "\n[solver]\n" in text
    assert "\nevery = 10\n" in text
    text = text.replace("\nevery = 10\n", f"\nevery = {EVERY['every']}\n")
    path = base / f"input_{step}.toml"
    path.write_text(text.replace("\n[solver]\n", f'\n[solver]\nstep = "{step}"\n'))
    return path


def run(revs: float, out: Path) -> dict[str, Any]:
    """One RM run of ``revs`` revolutions; its figures."""
    args = [EXE, "run", str(step_input(out.parent)), "--model", "rm", "--revolutions",
            str(revs), "--no-plots", "--out", str(out), "--json"]
    load0 = load()
    t = time.perf_counter()
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    code, rss = _wait(proc)
    wall = time.perf_counter() - t
    stdout = proc.stdout.read() if proc.stdout else ""
    if code != 0:
        raise RuntimeError(f"{' '.join(args)}: exit {code}: {proc.stderr.read()[-2000:]}")
    data = json.loads(stdout)
    ck = out / "checkpoint.npz"
    return {"revolutions": revs, "wall_s": wall, "peak_rss_mb": rss,
            "results_mb": (out / "results.nc").stat().st_size / 1e6,
            "restart_file_mb": ck.stat().st_size / 1e6 if ck.exists() else 0.0,
            "samples": data["samples"], "steps": data.get("steps"),
            "timings": data.get("timings"), "load_start": load0, "load_end": load()}


def bench_rss(revolutions: list[float], repeat: int, base: Path) -> dict[str, Any]:
    rows: dict[str, list[dict[str, Any]]] = {str(r): [] for r in revolutions}
    for i in range(repeat):                     # interleaved
        for r in revolutions:
            out = base / f"rss_{r}_{i}"
            rows[str(r)].append(run(r, out))
            print(json.dumps({k: v for k, v in rows[str(r)][-1].items() if k != "timings"}),
                  file=sys.stderr)
    summary = {r: {"peak_rss_mb_median": statistics.median(x["peak_rss_mb"] for x in v),
                   "peak_rss_mb_min": min(x["peak_rss_mb"] for x in v),
                   "wall_s_median": statistics.median(x["wall_s"] for x in v),
                   "results_mb": v[0]["results_mb"]} for r, v in rows.items()}
    first, last = str(revolutions[0]), str(revolutions[-1])
    ratio = summary[last]["peak_rss_mb_median"] / summary[first]["peak_rss_mb_median"]
    return {"runs": rows, "summary": summary, "rss_ratio_last_to_first": ratio}


def _restart_time(folder: Path) -> float:
    from planetflex.runs.restart import CHECKPOINT, read_checkpoint

    try:
        return float(read_checkpoint(folder / CHECKPOINT, state=False).meta["time"])
    except Exception:                           # not there yet, or being replaced
        return -1.0


def history_input(base: Path, seconds: float) -> Path:
    """The committed input driven by a synthetic wind-turbine torque history of
    ``seconds`` s (``loads.profile = "file"``, a CSV at the 6.25 ms of an OpenFAST output,
    in units of T0): a 0.05 Hz swell of 8 %, a 0.3 Hz gust component of 4 % and
    low-passed noise of 3 %, seeded; the compiled step."""
    import numpy as np

    t = np.arange(0.0, seconds + 1.0, 0.00625)
    rng = np.random.default_rng(15)
    noise = np.convolve(rng.standard_normal(t.size), np.ones(160) / 160.0, mode="same")
    q = (1.0 + 0.08 * np.sin(2 * np.pi * 0.05 * t) + 0.04 * np.sin(2 * np.pi * 0.3 * t + 1.0)
         + 0.03 * noise / noise.std())
    csv = base / "torque_history.csv"
    rows = (f"{a:.5f},{b:.6f}" for a, b in zip(t, q, strict=True))
    csv.write_text("time,torque\n" + "\n".join(rows))
    text = step_input(base).read_text()
    old = 'profile = "constant"'
    assert old in text
    return _write(base / "input_history.toml", text.replace(
        old, f'profile = "file"\nprofile_file = "{csv}"\nprofile_units = "T0"'))


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def bench_kill(revs: float, kill_at: float, base: Path, history: float | None
               ) -> dict[str, Any]:
    """A run of ``revs`` revolutions (or, with ``history``, of that many seconds of a
    torque history) killed once its restart file is past ``kill_at`` of it, resumed."""
    out = base / "killed"
    from planetflex.config import load_config

    if history is not None:
        cfg_file = history_input(base, history)
        span = ["--duration", str(history)]
        expected = history
    else:
        cfg_file = step_input(base)
        span = ["--revolutions", str(revs)]
        expected = 2 * math.pi * revs / load_config(INPUT).loads.rated_carrier_speed
    args = [EXE, "run", str(cfg_file), "--model", "rm", *span, "--no-plots", "--out",
            str(out), "--json"]
    load0 = load()
    t = time.perf_counter()
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    while proc.poll() is None and _restart_time(out) < kill_at * expected:
        time.sleep(1.0)
    at = _restart_time(out)
    proc.send_signal(signal.SIGKILL)
    code, rss1 = _wait(proc)
    wall1 = time.perf_counter() - t
    ck_mb = (out / "checkpoint.npz").stat().st_size / 1e6
    t = time.perf_counter()
    res = subprocess.Popen([EXE, "resume", str(out), "--no-plots", "--json"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    code2, rss2 = _wait(res)
    wall2 = time.perf_counter() - t
    if code2 != 0:
        raise RuntimeError(f"resume failed: {res.stderr.read()[-2000:] if res.stderr else ''}")
    data = json.loads(res.stdout.read() if res.stdout else "{}")
    return {"revolutions": revs, "killed_exit": code, "restart_time_s": at,
            "expected_time_s": expected, "first_part_wall_s": wall1, "first_part_rss_mb": rss1,
            "resume_wall_s": wall2, "resume_rss_mb": rss2, "restart_file_mb": ck_mb,
            "status": data.get("status"), "final_theta_c_rev": data["final_theta_c"] /
            (2 * math.pi), "samples": data["samples"], "results_mb":
            (out / "results.nc").stat().st_size / 1e6, "load_start": load0,
            "load_end": load()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mode", choices=("rss", "kill"))
    ap.add_argument("--revolutions", type=float, nargs="+", default=[1.0, 20.0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--kill-at", type=float, default=0.5)
    ap.add_argument("--history", type=float, default=None,
                    help="kill: drive the run by a synthetic torque history of this many s")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--save", default=None)
    ap.add_argument("--keep", default=None, help="folder for the runs (default: temporary)")
    ap.add_argument("--every", type=int, default=10, help="output.every of the runs")
    a = ap.parse_args()
    EVERY["every"] = a.every
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(a.keep) if a.keep else Path(tmp)
        base.mkdir(parents=True, exist_ok=True)
        if a.mode == "rss":
            res = bench_rss(a.revolutions, a.repeat, base)
        else:
            res = bench_kill(a.revolutions[-1], a.kill_at, base, a.history)
        res["disk_mb"] = _size(base)
    emit({"benchmark": f"long_run_{a.mode}", "machine": machine(), "input": INPUT.name,
          "output_every": a.every,
          **res}, a.json, a.save)


if __name__ == "__main__":
    main()
