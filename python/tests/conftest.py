"""Fixtures of the pytest suite: the repository, its examples and the built `flexarm` CLI."""
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"


def _cli() -> pathlib.Path:
    """The release `flexarm` binary: $FLEXARM_BIN, else built with cargo (a no-op when fresh)."""
    if os.environ.get("FLEXARM_BIN"):
        return pathlib.Path(os.environ["FLEXARM_BIN"])
    subprocess.run(
        ["cargo", "build", "--release", "-q", "-p", "flexarm-cli"], cwd=REPO, check=True
    )
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    if not target.is_absolute():
        target = REPO / target
    return target / "release" / "flexarm"


@pytest.fixture(scope="session")
def cli():
    exe = _cli()
    assert exe.is_file(), f"no flexarm binary at {exe}"

    def run(*args, check=True):
        return subprocess.run(
            [str(exe), *map(str, args)], capture_output=True, text=True, check=check
        )

    return run


@pytest.fixture
def example():
    return lambda name: EXAMPLES / name
