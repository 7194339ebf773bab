"""What a user installs carries what it needs: the installed distribution has both
licence texts, the licence expression and numpy as its only requirement; the sdist
built from this checkout holds every file its own test suite reads (the examples,
the README, the core's Rust sources for the API parity test) and the licences.
``make sdist-check`` goes further and runs the whole suite against a wheel built
from the sdist."""

from __future__ import annotations

import shutil
import subprocess
import sys
import tarfile
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
LICENCES = ("LICENSE-MIT", "LICENSE-APACHE")


def test_the_installed_distribution_carries_the_licences_and_its_metadata() -> None:
    distribution = metadata.distribution("diffdrive")
    files = {Path(str(f)).name: f for f in distribution.files or []}
    for name in LICENCES:
        assert name in files, f"{name} is not in the installed wheel"
        text = Path(str(distribution.locate_file(files[name]))).read_text(encoding="utf-8")
        assert ("Apache License" if "APACHE" in name else "MIT License") in text
    meta = distribution.metadata
    assert meta["License-Expression"] == "MIT OR Apache-2.0"
    assert sorted(meta.get_all("License-File") or []) == sorted(LICENCES)
    required = [r for r in meta.get_all("Requires-Dist") or [] if "extra ==" not in r]
    assert [r.split(">")[0].split("=")[0].strip() for r in required] == ["numpy"]
    assert "example.invalid" not in str(meta)


def test_the_sdist_holds_what_its_tests_read(tmp_path: Path) -> None:
    maturin = shutil.which("maturin", path=str(Path(sys.executable).parent))
    if maturin is None or not (ROOT / "pyproject.toml").is_file():
        pytest.skip("needs maturin and the source tree")
    subprocess.run([maturin, "sdist", "--out", str(tmp_path)], cwd=ROOT, check=True, capture_output=True)
    (sdist,) = tmp_path.glob("diffdrive-*.tar.gz")
    with tarfile.open(sdist) as archive:
        names = {name.split("/", 1)[1] for name in archive.getnames() if "/" in name}
    needed = {*LICENCES, *(f"crates/core/{n}" for n in LICENCES), "README.md", "pyproject.toml"}
    needed |= {str(p.relative_to(ROOT)) for p in (ROOT / "examples").glob("*.py")}
    needed |= {str(p.relative_to(ROOT)) for p in (ROOT / "crates/py/tests").glob("*.py")}
    needed |= {str(p.relative_to(ROOT)) for p in (ROOT / "crates/core/src").rglob("*.rs")}
    missing = sorted(needed - names)
    assert not missing, f"not in the sdist: {missing}"
    # Nothing that is not the product's: no CI scripts, benchmarks or fuzz corpus.
    assert not any(n.startswith((".ci/", "benches/", "fuzz/", "target/")) for n in names), names
