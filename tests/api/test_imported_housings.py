"""A user's reduced housing through the service (backend/api/housings.py,
worker/imported_housings.py) on a real SQLite file and the real engine: uploaded once, named
by its SHA-256 in designs, copied to the worker's machine and run on; a path on the server is
refused; ``ringwhirl submit`` uploads a design's local file itself. Reference for the run: the
same housing built in (issue 3's import round trip: exported and imported, the same modes)."""

from __future__ import annotations

import hashlib
import io
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from backend.db import repo
from backend.db.models import DesignRow, ImportedHousingRow, RunRow
from backend.db.session import session_factory
from tests.conftest import ROOT
from tests.engine.test_full_linear import design
from worker.engine.housing.cache import cb_cached
from worker.engine.housing.io import save_npz
from worker.housing_store import _housing_geometry


def _spec(**housing: object) -> dict:
    spec = design(0.1, settle=0.004, record=0.01, housing="builtin").model_dump()
    spec["operating"] = {"mode": "stepped", "speeds_rpm": [40000.0]}
    spec["housing"] = {**spec["housing"], **housing}
    return spec


@pytest.fixture(scope="module")
def module_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The module's housing cache folder, with the test design's built-in housing (built
    once) and that housing exported in the documented format as ``my_housing.npz``."""
    from backend.spec.design import Design

    folder = tmp_path_factory.mktemp("cache")
    geo = _housing_geometry(Design.model_validate(_spec()))
    assert geo is not None
    cb, _ = cb_cached(*geo, directory=folder)
    save_npz(cb, folder / "my_housing.npz")
    return folder


@pytest.fixture
def housing_npz(module_cache: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The exported housing; the engine's and the worker's cache folder is the module's."""
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(module_cache))
    return module_cache / "my_housing.npz"


def _upload(api_client, data: bytes, name: str = "my_housing.npz"):  # type: ignore[no-untyped-def]
    return api_client.post("/api/v1/housings", params={"name": name}, content=data,
                           headers={"Content-Type": "application/octet-stream"})


def test_an_uploaded_housing_is_stored_once_and_checked(api_client, housing_npz: Path) -> None:  # type: ignore[no-untyped-def]
    data = housing_npz.read_bytes()
    first = _upload(api_client, data)
    assert first.status_code == 201, first.text
    got = first.json()
    assert got["sha256"] == hashlib.sha256(data).hexdigest() and got["size_bytes"] == len(data)
    assert got["info"]["interface_shape"][0] == 2 and got["info"]["n_coordinates"] > 0
    again = _upload(api_client, data, "same file, other name")
    assert again.status_code == 200 and again.json()["sha256"] == got["sha256"]
    assert [h["sha256"] for h in api_client.get("/api/v1/housings").json()] == [got["sha256"]]
    assert api_client.get(f"/api/v1/housings/{got['sha256']}").json()["name"] == "my_housing.npz"
    assert api_client.get(f"/api/v1/housings/{'0' * 64}").status_code == 404

    with np.load(housing_npz) as z:
        fields = {k: z[k] for k in z.files}

    def npz(**changed: object) -> bytes:
        out = io.BytesIO()
        np.savez(out, **{k: v for k, v in {**fields, **changed}.items() if v is not None})
        return out.getvalue()

    nan_m = fields["M"].copy()
    nan_m[0, 0] = np.nan
    one_bore = npz(interface_shape=np.array([1, *fields["interface_shape"][1:]]),
                   interface_xyz=fields["interface_xyz"][: len(fields["interface_xyz"]) // 2])
    huge_buf = io.BytesIO()  # an array whose header claims 10^12 entries (8 TB), no data
    with zipfile.ZipFile(huge_buf, "w") as archive, archive.open("output_rows.npy", "w") as f:
        np.lib.format.write_array_header_1_0(f, {"descr": "<f8", "fortran_order": False,
                                                 "shape": (10**6, 10**6)})
    huge = huge_buf.getvalue()
    for bad, says in ((b"not a zip file", "not a readable .npz"), (npz(K=None), "K: missing"),
                      (npz(M=nan_m), "M: holds NaN"), (one_bore, "needs 2"),
                      (npz(K=fields["K"] - 2 * np.eye(len(fields["K"])) * fields["K"].max()),
                       "positive definite"),
                      (huge, "MB: at most")):
        r = _upload(api_client, bad)
        assert r.status_code == 422, (says, r.text)
        item = r.json()["detail"][0]
        assert item["field"] == "<body>" and says in item["rule"], item


def test_designs_name_uploaded_housings_not_paths(api_client, housing_npz: Path) -> None:  # type: ignore[no-untyped-def]
    def post(spec: dict):  # type: ignore[no-untyped-def]
        return api_client.post("/api/v1/designs", json={"name": "imported", "spec": spec})

    by_path = post(_spec(model="npz", npz_path=str(housing_npz)))
    assert by_path.status_code == 422
    assert by_path.json()["detail"][0]["field"] == "housing.npz_path"
    unknown = post(_spec(model="npz", npz_sha256="a" * 64))
    assert unknown.status_code == 422
    assert unknown.json()["detail"][0]["field"] == "housing.npz_sha256"
    both = post(_spec(model="npz", npz_sha256="a" * 64, npz_path="x.npz"))
    assert both.status_code == 422 and "not both" in both.json()["detail"][0]["rule"]
    sha = _upload(api_client, housing_npz.read_bytes()).json()["sha256"]
    assert post(_spec(model="npz", npz_sha256=sha)).status_code == 201


def test_a_run_on_an_uploaded_housing_uses_the_same_model(
        api_client, sqlite_url: str, housing_npz: Path) -> None:  # type: ignore[no-untyped-def]
    """The worker copies the upload into its cache folder (checked by SHA-256) and runs on
    it: the run's housing modes are the built-in housing's it was exported from; a design
    whose upload has gone from the database fails with that reason."""
    from backend.spec.design import Design
    from worker.engine.full.model import build_housing
    from worker.engine.params import from_design
    from worker.engine.runup import housing_modes_summary
    from worker.tasks import run_design

    sha = _upload(api_client, housing_npz.read_bytes()).json()["sha256"]
    d = api_client.post("/api/v1/designs", json={"name": "imported",
                                                 "spec": _spec(model="npz", npz_sha256=sha)})
    runs = [api_client.post(f"/api/v1/designs/{d.json()['id']}/runs", json={}).json()["id"]
            for _ in range(2)]
    assert run_design(runs[0]) == "succeeded"
    local = housing_npz.parent / f"housing_imported_{sha}.npz"
    assert hashlib.sha256(local.read_bytes()).hexdigest() == sha
    builtin = Design.model_validate(_spec())
    reference = housing_modes_summary(build_housing(builtin, from_design(builtin)))
    with session_factory(sqlite_url)() as s:
        run = s.get(RunRow, runs[0])
        assert run is not None and run.result is not None
        modes = run.result.summary["housing"]
        assert run.result.summary["engine_builds"][0].endswith("-superlu") is False
        s.delete(s.get(ImportedHousingRow, sha))
        s.commit()
    assert modes["n_coordinates"] == reference["n_coordinates"]
    np.testing.assert_allclose(modes["frequencies_Hz"], reference["frequencies_Hz"], rtol=1e-7)
    local.unlink()
    assert run_design(runs[1]) == "failed"
    with session_factory(sqlite_url)() as s:
        failed = s.get(RunRow, runs[1])
        assert failed is not None and "no uploaded housing" in (failed.error or "")


def test_ringwhirl_submit_uploads_the_designs_housing_file(
        housing_npz: Path, tmp_path: Path, live_stack) -> None:  # type: ignore[no-untyped-def]
    """A design naming a local .npz: ``ringwhirl submit`` uploads it and sends the design
    with its SHA-256 (the file on disk stays as it is), and a local ``ringwhirl run`` refuses
    a SHA-256 (exit 2: only the service's workers can read an upload)."""
    spec = _spec(model="npz", npz_path=str(housing_npz))
    (tmp_path / "d.json").write_text(json.dumps(spec))
    cli = [sys.executable, "-m", "backend.cli"]
    p = subprocess.run([*cli, "submit", str(tmp_path / "d.json"), "--server", live_stack.api_url],
                       capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert p.returncode == 0, p.stderr
    sha = hashlib.sha256(housing_npz.read_bytes()).hexdigest()
    assert f"uploaded as {sha}" in p.stderr
    sent = json.loads(p.stdout.splitlines()[0])
    with session_factory(live_stack.env["RINGWHIRL_DATABASE_URL"])() as s:
        stored = s.get(DesignRow, sent["design_id"])
        assert stored is not None
        assert stored.spec["housing"]["npz_sha256"] == sha
        assert "npz_path" not in stored.spec["housing"]
        run = s.get(RunRow, sent["run_id"])
        assert run is not None
        repo.request_cancel(s, run)  # (the stack's worker need not compute it)
    assert json.loads((tmp_path / "d.json").read_text())["housing"]["npz_path"]
    spec_sha = _spec(model="npz", npz_sha256=sha)
    (tmp_path / "e.json").write_text(json.dumps(spec_sha))
    local = subprocess.run([*cli, "run", str(tmp_path / "e.json"), "--out", str(tmp_path / "o")],
                           capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert local.returncode == 2 and "housing.npz_sha256" in local.stderr
