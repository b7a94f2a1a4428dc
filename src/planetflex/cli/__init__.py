"""The ``planetflex`` command line. Each command lives in its own module with ``register``.

Errors the user can fix (:class:`~planetflex.errors.PlanetflexError`) print one line on stderr
and exit with the error's code (2 for bad input); nothing prints a traceback for them.
"""

from __future__ import annotations

import sys
import warnings
from typing import Any

import typer
import typer.main

from planetflex.cli import (
    geometry_cmd,
    init_cmd,
    modes_cmd,
    plot_cmd,
    quasistatic_cmd,
    rate_cmd,
    recover_cmd,
    resume_cmd,
    run_cmd,
    study_cmd,
    tvms_cmd,
    validate_cmd,
)
from planetflex.errors import PlanetflexError

app = typer.Typer(
    name="planetflex",
    help="Dynamics of planetary gear trains with flexible ring gear and carrier "
         "(Tan et al., MMT 186 (2023) 105348). Without CONFIG a command uses the embedded "
         "default: the paper's 5-planet wind-turbine stage.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)



@app.callback()
def _root() -> None:
    """planetflex: planetary gear train dynamics."""


for _module in (init_cmd, geometry_cmd, tvms_cmd, modes_cmd, quasistatic_cmd, run_cmd,
                plot_cmd, study_cmd, recover_cmd, resume_cmd, rate_cmd, validate_cmd):
    _module.register(app)


def _warning_line(message: Warning | str, category: type[Warning], filename: str,
                  lineno: int, file: object = None, line: str | None = None) -> None:
    """Deprecations of input keys (FutureWarning) as one line on stderr."""
    print(f"planetflex: warning: {message}", file=sys.stderr)


_COMMAND: list[object] = []


def _command() -> Any:
    """The click command of ``app``, built once (typer rebuilds it on every ``app()`` call,
    about 40 ms: a script or test that calls :func:`main` many times pays it once)."""
    if not _COMMAND:
        _COMMAND.append(typer.main.get_command(app))
    return _COMMAND[0]


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI, turning planetflex errors into one line and an exit code."""
    with warnings.catch_warnings():
        warnings.simplefilter("always", FutureWarning)
        warnings.showwarning = _warning_line
        return _main(argv)


def _main(argv: list[str] | None) -> int:
    try:
        # without standalone mode typer returns the code of an Exit, Ctrl-C's 130 included
        rv = _command()(args=argv, standalone_mode=False)
    except PlanetflexError as exc:
        print(f"planetflex: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except typer.Abort:
        print("planetflex: aborted", file=sys.stderr)
        return 130
    except Exception as exc:  # click usage errors (vendored by typer) carry their own exit code
        show = getattr(exc, "show", None)
        code = getattr(exc, "exit_code", None)
        if callable(show) and isinstance(code, int):
            show()
            return code
        raise
    return rv if isinstance(rv, int) else 0


if __name__ == "__main__":
    sys.exit(main())
