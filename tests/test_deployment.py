"""The team deployment file is accepted by Docker Compose (config only: no engine here)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _compose() -> list[str]:
    docker = shutil.which("docker")
    if docker and subprocess.run([docker, "compose", "version"],
                                 capture_output=True).returncode == 0:
        return [docker, "compose"]
    legacy = shutil.which("docker-compose")
    if legacy:
        return [legacy]
    pytest.fail("neither `docker compose` nor `docker-compose` is installed (make test installs "
                "Debian's docker-compose)")


def test_compose_config_is_valid() -> None:
    p = subprocess.run([*_compose(), "-f", str(ROOT / "docker-compose.yml"), "config"],
                       capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    for service in ("api:", "worker:", "redis:", "postgres:"):
        assert service in p.stdout
    assert p.stdout.count("healthcheck:") == 4


def test_ci_runs_the_readme_test_command() -> None:
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in readme and "make run" in readme
    assert "make test" in ci
