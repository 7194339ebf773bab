"""The command line: the ``diffdrive`` console script that installing the package
puts on PATH, and ``python -m diffdrive``, which is the same program. Both are run
as a user would, in a subprocess."""

from __future__ import annotations

import subprocess
import sys
import sysconfig
from importlib import metadata
from pathlib import Path

import pytest

import diffdrive


def console_script() -> Path:
    """The ``diffdrive`` script installed beside this interpreter."""
    script = Path(sysconfig.get_path("scripts")) / "diffdrive"
    if not script.exists():
        pytest.fail(f"{script} missing: the wheel does not install the console script")
    return script


def run(*command: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(c) for c in command], capture_output=True, text=True, timeout=60)


def test_the_console_script_is_declared_by_the_installed_package() -> None:
    (entry,) = metadata.entry_points(group="console_scripts", name="diffdrive")
    assert entry.value == "diffdrive.__main__:main"
    assert entry.dist is not None and entry.dist.name == "diffdrive"


@pytest.mark.parametrize("how", ["console script", "python -m"])
def test_version_prints_the_installed_version(how: str) -> None:
    program = [console_script()] if how == "console script" else [sys.executable, "-m", "diffdrive"]
    expected = f"diffdrive {metadata.version('diffdrive')}"
    assert diffdrive.__version__ == metadata.version("diffdrive")
    for arguments in (["--version"], ["version"]):
        done = run(*program, *arguments)
        assert done.returncode == 0, done.stderr
        assert done.stdout.strip() == expected


def test_help_names_the_program_and_lists_the_subcommands() -> None:
    done = run(console_script(), "--help")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: diffdrive ")
    for word in ("demo", "version", "--version"):
        assert word in done.stdout
    module = run(sys.executable, "-m", "diffdrive", "--help")
    assert module.returncode == 0 and module.stdout.startswith("usage: python -m diffdrive ")
    demo = run(console_script(), "demo", "--help")
    assert demo.returncode == 0 and "--out" in demo.stdout and "--seed" in demo.stdout


def test_usage_errors_exit_2_with_a_message() -> None:
    for arguments in ([], ["no-such-command"], ["demo", "--seed", "x"]):
        done = run(console_script(), *arguments)
        assert done.returncode == 2, (arguments, done.stdout)
        assert done.stderr.startswith("usage: diffdrive "), done.stderr
