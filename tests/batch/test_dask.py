"""--scheduler: the same batch on a Dask distributed cluster gives the same bytes as a local run.

The cluster is a LocalCluster of two spawned worker processes on the
loopback address, started from this process after it has rendered in
process (Dask spawns its workers; a fork would abort Numba's OpenMP layer).
"""

from __future__ import annotations

import pytest

pytest.importorskip("distributed", reason="needs the cluster extra: pip install -e '.[test,cluster]'")

from scanshade.batch import jobs  # noqa: E402
from scanshade.batch.sheet import SHEET_NAME  # noqa: E402
from scanshade.scene.materials import PRESETS  # noqa: E402

from .conftest import tiny_scene  # noqa: E402


@pytest.fixture(scope="module")
def scheduler():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        yield cluster.scheduler_address


def test_the_material_table_on_dask_is_byte_identical_to_a_local_run(tmp_path, cli, scheduler):
    local, remote = tmp_path / "local", tmp_path / "dask"
    assert cli("materials", "-o", local, "--size", "24x24", "--jobs", "1").exit_code == 0
    result = cli("materials", "-o", remote, "--size", "24x24", "--scheduler", scheduler)
    assert result.exit_code == 0, result.output
    assert f"{len(PRESETS)} done, 0 skipped, 0 failed" in result.stdout
    assert f"(Dask scheduler {scheduler})" in result.stdout
    for name in [f"{n}.png" for n in PRESETS] + [SHEET_NAME]:
        assert (local / name).read_bytes() == (remote / name).read_bytes(), name
    again = cli("materials", "-o", remote, "--size", "24x24", "--scheduler", scheduler)
    assert f"0 done, {len(PRESETS)} skipped" in again.stdout


def test_a_broken_scene_fails_alone_on_the_cluster_too(tmp_path, cli, scheduler):
    good = tiny_scene(tmp_path / "good.toml")
    # The scene loads (its mesh file is readable); the mesh fails to parse on the worker.
    (tmp_path / "bad.ply").write_text("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")
    broken = tmp_path / "broken.toml"
    broken.write_text('[[object]]\nmesh = "bad.ply"\n')
    result = cli("batch", good, broken, "-o", tmp_path / "out", "--scheduler", scheduler)
    assert result.exit_code == 1
    assert "1 done, 0 skipped, 1 failed" in result.stdout
    assert f"scanshade: failed: {broken}: [object.0] mesh:" in result.stderr
    assert "cannot be read as a mesh" in result.stderr


def test_an_unreachable_scheduler_is_one_line_and_exit_2(tmp_path, cli, monkeypatch):
    monkeypatch.setattr(jobs, "CONNECT_TIMEOUT", 1.0)
    result = cli("batch", tiny_scene(tmp_path / "s.toml"), "-o", tmp_path / "out",
                 "--scheduler", "tcp://127.0.0.1:9")
    assert result.exit_code == 2
    assert result.stderr.startswith("scanshade: error: cannot reach the Dask scheduler at tcp://127.0.0.1:9")
    assert len(result.stderr.strip().splitlines()) == 1
