"""Atomic writes (planetflex.atomic, plots.save): a failed write leaves the old file and no
temporary; figures are real files of the format their suffix names."""

from __future__ import annotations

from pathlib import Path

import pytest
from matplotlib.figure import Figure

from planetflex.atomic import atomic_target, write_atomic, write_text_atomic
from planetflex.plots.save import save_figure


def _leftovers(folder: Path) -> list[Path]:
    return [p for p in folder.iterdir() if p.name.endswith(".tmp")]


def test_failed_write_keeps_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "a.txt"
    write_text_atomic(target, "old\n")

    def broken(fh: object) -> None:
        fh.write(b"half a fi")  # type: ignore[attr-defined]
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        write_atomic(target, broken)
    assert target.read_text() == "old\n"
    assert _leftovers(tmp_path) == []


def test_interrupt_inside_a_path_writer_cleans_up(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "r.nc"
    with pytest.raises(KeyboardInterrupt), atomic_target(target) as tmp:
        tmp.write_bytes(b"x")
        raise KeyboardInterrupt
    assert not target.exists()
    assert _leftovers(target.parent) == []


def test_figures_are_written_in_the_suffix_format(tmp_path: Path) -> None:
    fig = Figure()
    fig.subplots().plot([0, 1], [1, 0])
    png = save_figure(fig, tmp_path / "f.png", dpi=50)
    pdf = save_figure(fig, tmp_path / "deep" / "f.pdf")
    svg = save_figure(fig, tmp_path / "f.svg")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert pdf.read_bytes()[:5] == b"%PDF-"
    assert b"<svg" in svg.read_bytes()[:400]
    assert _leftovers(tmp_path) == [] and _leftovers(tmp_path / "deep") == []


def test_files_get_the_mode_of_a_plain_open(tmp_path: Path) -> None:
    """mkstemp creates 0600 files; the written file has the mode open() would give it."""
    import os

    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    done = write_text_atomic(tmp_path / "atomic.txt", "x")
    assert os.stat(done).st_mode & 0o777 == os.stat(plain).st_mode & 0o777
