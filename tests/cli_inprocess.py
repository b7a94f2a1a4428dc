"""The ``planetflex`` command line called in the test process (issue 12: keep ``make test``
short).

``cli(*args)`` runs :func:`planetflex.cli.main` with stdout and stderr captured and returns
what ``subprocess.run([sys.executable, "-m", "planetflex", *args], capture_output=True,
text=True)`` returns: the exit code ``main`` gives ``python -m planetflex`` and both streams
as text. A separate process would import everything and compile the numba kernels again
(their cache is off: its index files are pickles), 10-30 s per call on the shared 2-core
host. Tests that need a process of their own keep ``subprocess``: ``python -m planetflex``
itself (test_config.py, test_geometry.py::test_cli_geometry_json,
test_modifications.py::test_lead_corrected_example_is_valid), a killed or locked run, two
processes racing for a cache entry, a Dask cluster.
"""

from __future__ import annotations

import contextlib
import io
import subprocess

from planetflex.cli import main


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    """``planetflex ARGS`` in this process: exit code, stdout and stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return subprocess.CompletedProcess(["planetflex", *args], code, out.getvalue(),
                                       err.getvalue())
