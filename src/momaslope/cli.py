"""The ``momaslope`` command line: thin glue over the library; every error is one ``error:`` line, exit 2."""

from __future__ import annotations

import sys
from typing import Optional

import click
from rich.console import Console
from rich.table import Table

from .errors import ModelError, RobotFileError, ScenarioError

__all__ = ["cli", "main"]

_USER_ERRORS = (RobotFileError, ModelError, ScenarioError)


class UserError(Exception):
    """Raised inside commands for bad input that the library does not already name."""


def _console() -> Console:
    return Console(highlight=False, soft_wrap=True)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="momaslope")
def cli() -> None:
    """Dynamics and adaptive neural-fuzzy control of nonholonomic mobile manipulators on a slope."""


@cli.command("robots")
def robots_command() -> None:
    """List the builtin robots."""
    from .robot import builtin_robots, load_robot
    table = Table("name", "n", "mass (kg)", "description")
    for name in builtin_robots():
        robot = load_robot(name)
        table.add_row(name, str(robot.n_joints), f"{robot.total_mass:.2f}", robot.description)
    _console().print(table)


@cli.command("check-model")
@click.argument("robot", default="pioneer3dx-powercube4")
@click.option("--slope", type=click.FloatRange(0.0, 60.0, max_open=True), default=30.0, show_default=True,
              help="Slope angle in degrees, 0 <= slope < 60.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the random configurations.")
@click.option("--samples", type=click.IntRange(1, 1000), default=5, show_default=True,
              help="Random configurations per check.")
def check_model_command(robot: str, slope: float, seed: int, samples: int) -> None:
    """Check the integrated model's invariants (eqs. 1-9) on ROBOT (builtin name or TOML path).

    Prints check, measured value, tolerance and result; exits 0 only if all pass.
    """
    from .analysis.model_checks import check_model
    from .model import SlopeModel
    from .robot import load_robot
    model = SlopeModel(load_robot(robot), slope)
    results = check_model(model, seed=seed, samples=samples)
    table = Table("check", "measured", "tolerance", "result",
                  title=f"{model.robot.name} on a {slope:g}° slope (n = {model.n_joints}, seed {seed})")
    for result in results:
        bound = "> " if result.detail == "must be > 0" else "<= "
        table.add_row(result.name, f"{result.value:.3e}", f"{bound}{result.tolerance:.0e}",
                      "pass" if result.passed else "FAIL")
    console = _console()
    console.print(table)
    failed = [result.name for result in results if not result.passed]
    if failed:
        console.print(f"{len(failed)} of {len(results)} checks failed")
        sys.exit(1)
    console.print(f"all {len(results)} checks passed")


def main(argv: Optional[list[str]] = None) -> int:
    """Entry point of the console script; returns the exit status."""
    try:
        cli.main(args=argv, prog_name="momaslope", standalone_mode=False)
    except click.exceptions.NoArgsIsHelpError as exc:
        click.echo(exc.ctx.get_help() if exc.ctx else str(exc))
        return 0
    except click.UsageError as exc:
        print(f"error: {exc.format_message()}", file=sys.stderr)
        return 2
    except click.exceptions.Abort:
        print("error: aborted", file=sys.stderr)
        return 130
    except (*_USER_ERRORS, UserError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 1
    return 0


def _entry() -> None:
    sys.exit(main())


if __name__ == "__main__":
    _entry()
