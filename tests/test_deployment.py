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


def _declared_closure() -> set[str]:
    """The [project] dependencies of pyproject.toml and everything they require (extras
    followed), as normalised distribution names."""
    import tomllib
    from importlib import metadata

    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name

    todo = [Requirement(r) for r in
            tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]]
    seen: set[str] = set()
    followed: set[tuple[str, frozenset[str]]] = set()  # a later pkg[extra] is followed too
    while todo:
        req = todo.pop()
        name = canonicalize_name(req.name)
        key = (name, frozenset(req.extras))
        if key in followed:
            continue
        followed.add(key)
        seen.add(name)
        for sub in metadata.requires(req.name) or []:
            r = Requirement(sub)
            if r.marker is None or any(r.marker.evaluate({"extra": e}) for e in req.extras
                                        or [""]):
                todo.append(r)
    return seen


def test_runtime_imports_are_declared_dependencies() -> None:
    """Every third-party module that backend/ and worker/ import (lazy imports included, e.g.
    `ringwhirl submit`'s HTTP client) comes with `pip install .` (the Docker image's install,
    no dev extras), not only with the dev tools. Limits: top-level names only (a module that
    several distributions provide passes if one is declared), and what is loaded by name
    (SQLAlchemy dialects, uvicorn's loops, Celery transports) is not seen."""
    import ast
    import sys
    from importlib import metadata

    from packaging.utils import canonicalize_name

    modules: dict[str, str] = {}
    for path in [*(ROOT / "backend").rglob("*.py"), *(ROOT / "worker").rglob("*.py")]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for n in names:
                modules.setdefault(n.split(".")[0], str(path.relative_to(ROOT)))
    local = {"backend", "worker"}
    dists = metadata.packages_distributions()
    closure = _declared_closure()
    missing = []
    for mod, where in sorted(modules.items()):
        if mod in sys.stdlib_module_names or mod in local:
            continue
        provided = {canonicalize_name(d) for d in dists.get(mod, [])}
        assert provided, f"{mod} (imported in {where}) is not installed"
        if not provided & closure:
            missing.append(f"{mod} ({where}; distribution {', '.join(sorted(provided))})")
    assert not missing, "imported but not in [project] dependencies: " + "; ".join(missing)


def test_the_image_leaves_the_threading_layer_to_the_worker() -> None:
    """A NUMBA_THREADING_LAYER in the image would pin every worker to it (workqueue: one film
    thread); the worker chooses TBB itself (worker.engine.threading_layer)."""
    assert "NUMBA_THREADING_LAYER" not in (ROOT / "Dockerfile").read_text()
