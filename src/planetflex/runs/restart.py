"""Restart files of a dynamics run: ``OUT/checkpoint.npz`` (issue 15; docs/results.md).

A run with an output folder writes a restart file every ``output.checkpoint_every`` seconds
of wall time (and when SIGTERM or SIGINT stops it): the loop's whole state as data
(:mod:`planetflex.solve.snapshot`), the number of samples already on disk, the input it was
started with (``OUT/input.toml``, its SHA-256 in the file) and the package version. It is
taken at a step boundary right after every sample so far was written to
``OUT/results.partial/``, and written atomically (the previous restart file stays until the
new one is complete: a full disk or a kill while writing leaves it intact). The format is
numpy's ``.npz`` read with ``allow_pickle=False`` and two JSON documents: reading it
executes no code.

:func:`planetflex.runs.driver.resume_dynamics` rebuilds the run from ``OUT/input.toml``,
refuses (one line) when the input or the version differs, restores the state and continues:
the results equal those of an uninterrupted run bit for bit (same machine and thread count;
tests/test_restart.py).
"""

from __future__ import annotations

import hashlib
import json
import signal
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from planetflex.atomic import write_atomic
from planetflex.config import Config
from planetflex.errors import InputError
from planetflex.solve.integrator import StopRequested
from planetflex.solve.snapshot import capture, restore
from planetflex.version import __version__

CHECKPOINT = "checkpoint.npz"
INPUT = "input.toml"
#: the restart file's own format (a file of another format is refused)
FORMAT = 1


def input_hash(text: str, cfg: Config) -> str:
    """SHA-256 of the run's input: the input file's text and, for ``loads.profile = "file"``,
    the torque history it reads."""
    h = hashlib.sha256(text.encode())
    if cfg.loads.profile == "file" and cfg.loads.profile_file:
        p = Path(cfg.loads.profile_file)
        if p.is_file():
            h.update(p.read_bytes())
    return h.hexdigest()


def static_parts(loop: Any) -> dict[str, Any]:
    """The objects a resumed run rebuilds from its input (not in the restart file)."""
    ig = loop.ig
    return {"ig": ig, "problem": ig.problem, "basis": ig.basis, "propagator": ig.propagator,
            "settings": ig.settings}


def write_checkpoint(path: Path, loop: Any, meta: dict[str, Any]) -> Path:
    """Write the restart file of ``loop`` (at a step boundary) with ``meta``, atomically."""
    tree, arrays = capture(loop, static_parts(loop))
    entries: dict[str, np.ndarray] = {f"r{i}": a for i, a in enumerate(arrays)}
    entries["tree"] = np.frombuffer(json.dumps(tree, separators=(",", ":")).encode(),
                                    dtype=np.uint8)
    entries["meta"] = np.frombuffer(json.dumps({**meta, "format": FORMAT,
                                                "version": __version__}).encode(),
                                    dtype=np.uint8)
    return write_atomic(path, lambda f: np.savez(f, **entries))  # type: ignore[arg-type]


@dataclass(frozen=True)
class Checkpoint:
    """A restart file read back: its metadata, the state tree and its arrays."""

    meta: dict[str, Any]
    tree: Any
    arrays: list[np.ndarray]

    def restore_into(self, loop: Any) -> None:
        """Write the state into ``loop`` (built afresh from the same input and started)."""
        restore(loop, self.tree, self.arrays, static_parts(loop))


def read_checkpoint(path: Path, *, state: bool = True) -> Checkpoint:
    """The restart file at ``path`` (``state = False``: its metadata only); an InputError
    naming the file if it is missing or not a planetflex restart file."""
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(bytes(z["meta"]).decode())
            if not state:
                return Checkpoint(meta, None, [])
            tree = json.loads(bytes(z["tree"]).decode())
            arrays = [z[f"r{i}"] for i in range(sum(1 for k in z.files if k[0] == "r"))]
    except FileNotFoundError:
        raise InputError("DIR", str(path.parent), f"holds no restart file ({CHECKPOINT}): "
                         f"the run wrote none (output.checkpoint_every) or was started "
                         f"elsewhere") from None
    except (OSError, ValueError, KeyError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError("DIR", str(path.parent), f"{CHECKPOINT} is not a readable planetflex "
                         f"restart file ({type(exc).__name__}: {exc})") from None
    if meta.get("format") != FORMAT:
        raise InputError("DIR", str(path.parent), f"{CHECKPOINT} has format "
                         f"{meta.get('format')!r}, this planetflex reads {FORMAT}")
    return Checkpoint(meta, tree, arrays)


def check_resumable(meta: dict[str, Any], text: str, cfg: Config, folder: Path) -> None:
    """Refuse (InputError, one line) a resume whose input or package version differs."""
    if meta.get("version") != __version__:
        raise InputError("DIR", str(folder), f"the restart file was written by planetflex "
                         f"{meta.get('version')}, this is {__version__}: results would not "
                         f"continue exactly; rerun the whole run")
    if meta.get("input_sha256") != input_hash(text, cfg):
        raise InputError(INPUT, str(folder / INPUT), "differs from the input the run was "
                         "started with (its SHA-256 is in the restart file): restore it or "
                         "start a new run")


class Checkpointer:
    """Writes the restart files of one run (the loop's ``on_state``): every ``every``
    seconds of wall time and when a stop was asked for (SIGTERM, SIGINT), after ``save``
    has written every sample so far; a stop then raises :class:`RunStopped`."""

    def __init__(self, folder: Path, every: float, meta: dict[str, Any], save: Any) -> None:
        self.path = folder / CHECKPOINT
        self.every = every
        self.meta = meta
        self.save = save                   # () -> (samples on disk, last saved sample time)
        self.last = time.perf_counter()
        self.stop_signal: int | None = None

    def __call__(self, loop: Any, step: int) -> None:
        due = self.every > 0 and time.perf_counter() - self.last >= self.every
        if not (due or self.stop_signal is not None):
            return
        self.write(loop, step)
        if self.stop_signal is not None:
            raise RunStopped(self.stop_signal, step)

    def write(self, loop: Any, step: int) -> None:
        """Flush the samples, save them, write the restart file at step ``step``."""
        loop.flush_samples()
        samples, last = self.save()
        dt = loop.ig.settings.dt
        write_checkpoint(self.path, loop, {**self.meta, "step": step,
                                           "time": loop.t0 + step * dt,
                                           "n_steps": loop.n_steps, "samples": samples,
                                           "last_sample": last, "written": time.time()})
        self.last = time.perf_counter()


class RunStopped(StopRequested):
    """A run stopped by SIGTERM or SIGINT after writing its restart file (an interrupt:
    the loop ends as after Ctrl-C, exit code 128 + the signal's number)."""

    def __init__(self, signum: int, step: int) -> None:
        name = signal.Signals(signum).name
        super().__init__(f"stopped by {name} at step {step} (restart file written: "
                         f"planetflex resume continues the run)")
        self.signum = signum
        self.exit_code = 128 + signum


@contextmanager
def stop_on_signals(cp: Checkpointer) -> Iterator[None]:
    """SIGTERM and SIGINT ask ``cp`` to write a restart file at the next step boundary
    and stop (a second SIGINT interrupts at once, as Ctrl-C always did)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield                                   # signals reach the main thread only
        return

    def ask(signum: int, frame: Any) -> None:
        if signum == signal.SIGINT and cp.stop_signal is not None:
            raise KeyboardInterrupt
        cp.stop_signal = signum

    old = {s: signal.signal(s, ask) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
