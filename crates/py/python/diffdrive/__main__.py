"""Command line of diffdrive: ``diffdrive --help`` (the console script installed with
the package) or, equivalently, ``python -m diffdrive --help``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def _parser(prog: str) -> argparse.ArgumentParser:
    from diffdrive import __version__

    parser = argparse.ArgumentParser(
        prog=prog,
        description=(
            "Physics and control models for differential-drive mobile robots. "
            "Subcommands: `demo` runs every model on an illustrative robot, prints a "
            "summary and writes PNGs; `version` prints the package version."
        ),
    )
    parser.add_argument(
        "--version", action="version", version=f"diffdrive {__version__}", help="print the version and exit"
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    demo = commands.add_parser(
        "demo",
        help="run the demo (motor identification, PWM, figure-eight tracking, "
        "master-slave circle, UAV orbit, energy) and write PNGs",
        description=(
            "Run the diffdrive demo on built-in, illustrative defaults for a "
            "robot-soccer-sized robot: motor step response and identification from "
            "noisy data, PWM switched vs averaged, hand-point tracking of a figure "
            "eight, the master-slave circle, the UAV orbit emulation and the energy "
            "estimate against the notes' 2.55 h. Takes a few seconds."
        ),
    )
    demo.add_argument(
        "--out",
        metavar="DIR",
        default="demo-output",
        help="folder for the PNGs (default: ./demo-output; created if needed)",
    )
    demo.add_argument("--seed", type=int, default=2026, help="seed of the simulated sensor noise")
    demo.add_argument("--quiet", action="store_true", help="no progress lines")
    commands.add_parser("version", help="print the diffdrive version")
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "diffdrive") -> int:
    """Entry point of the ``diffdrive`` console script and of ``python -m diffdrive``:
    parses ``argv`` (default ``sys.argv[1:]``) and returns the exit status (0 on
    success; ``--help``, ``--version`` and usage errors exit through ``SystemExit``
    as argparse does, with status 0, 0 and 2)."""
    arguments = _parser(prog).parse_args(argv)
    if arguments.command == "version":
        from diffdrive import __version__

        print(f"diffdrive {__version__}")
        return 0
    from diffdrive import demo

    return demo.main(arguments.out, seed=arguments.seed, quiet=arguments.quiet)


if __name__ == "__main__":
    sys.exit(main(prog="python -m diffdrive"))
