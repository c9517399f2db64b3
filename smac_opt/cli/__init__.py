"""The `smac` command line. Each pipeline stage adds its commands from its own module.

Every `SmacError` becomes one line on stderr and the error's exit code
(2 bad input, 1 no solution); no traceback reaches the user. A file-system
error on a path the user gave is one line and exit 2; Ctrl-C is one line
and exit 130 (writes are atomic, so no file is left half-written).
"""

from __future__ import annotations

import sys

import typer
from typer.core import TyperGroup

from ..errors import SmacError


class _SmacGroup(TyperGroup):
    """Runs a sub-command and turns a `SmacError` into one line and an exit code."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except SmacError as exc:
            _fail(str(exc), exc.exit_code)
        except OSError as exc:  # a path that passed the checks but failed when used
            where = f"{exc.filename}: " if exc.filename else ""
            _fail(f"{where}{(exc.strerror or str(exc)).lower()}", 2)
        except KeyboardInterrupt:
            _fail("interrupted; every file written is complete (writes are atomic), later ones were not written",
                  130)


def _fail(message: str, code: int):
    """One line on stderr, whatever the message holds (file names may contain newlines)."""
    line = " ".join(message.replace("\r", " ").split("\n")).strip() or "failed"
    typer.echo(f"smac: error: {line}", err=True)
    raise typer.Exit(code) from None


app = typer.Typer(
    cls=_SmacGroup,
    name="smac",
    help="SMAC toolkit: smart blocks and inchworm builders - design, plan, simulate.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)

from . import demo as _demo  # noqa: E402,F401  (registers commands)
from . import structure as _structure  # noqa: E402,F401
from . import plan as _plan  # noqa: E402,F401
from . import design as _design  # noqa: E402,F401
from . import navigate as _navigate  # noqa: E402,F401
from . import simulate as _simulate  # noqa: E402,F401
from . import study as _study  # noqa: E402,F401
from . import view as _view  # noqa: E402,F401


def main() -> None:
    """Console-script entry point."""
    sys.exit(app())
