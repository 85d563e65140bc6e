"""The Dask path for real: a LocalCluster of 2 worker processes x 1 thread on 127.0.0.1."""

from __future__ import annotations

import time
import urllib.error
import urllib.request

import pytest

from analysis.errors import InputError
from analysis.readers import read_series
from dragcell.cli import main
from experiments.sweeps.execution import run_sweep
from experiments.sweeps.file import load_sweep
from experiments.sweeps.layout import read_summary
from experiments.sweeps.workers import connect

distributed = pytest.importorskip("distributed")
MODEL = 'point = "{point}"\n[set]\n"run.displacement_cm" = 5.0\n[axes]\nrate = [{rates}]\n'


@pytest.fixture(scope="module")
def worker_tmp(tmp_path_factory):
    """The workers' temporary directory (their ``TMPDIR``), inside pytest's own.

    A worker puts each point's run file in a ``dragcell-point-*`` directory there; a worker
    killed mid-point cannot remove its directory, which would otherwise stay in the system's
    temporary directory after every run of these tests.
    """
    return tmp_path_factory.mktemp("worker-tmp")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, worker_tmp):
    """A scheduler and two nanny-managed worker processes on the loopback interface.

    ``allowed-failures = 3`` (Dask's default, set explicitly): a task is rerun after its
    worker dies, and marked failed (KilledWorker) when a fourth worker dies holding it.  A death
    counts against every task the worker held, running or queued on it, so a lower limit
    would fail innocent neighbours of a killer task.  The scheduler's and workers' scratch
    space (Dask's ``dask-scratch-space``) and the workers' temporary files go to pytest's
    temporary directory, not the system's.
    """
    import dask

    with dask.config.set(
        {
            "distributed.scheduler.allowed-failures": 3,
            "temporary-directory": str(tmp_path_factory.mktemp("dask")),
        }
    ):
        with distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
            env={"TMPDIR": str(worker_tmp)},
        ) as lc:
            yield lc.scheduler_address


class TestDaskSweep:
    def test_real_dem_points_run_on_the_cluster(self, cluster, sweep_file, tmp_path, worker_tmp):
        # 0.6 cm of drive: shorter than the default start-up of a DEM run, so a shorter one
        sw = load_sweep(
            sweep_file("transient_cm = 0.1\n[axes]\ngamma = [0.66, 0.7]\nrate = [0.01]\n")
        )
        before = set(worker_tmp.iterdir())  # a killed worker's, if a test of that ran first
        result = run_sweep(sw, tmp_path / "out", scheduler=cluster)
        assert (result.ok, result.failed) == (2, 0)
        for p in sw.points:  # the workers returned the files, the coordinator stored them
            series = read_series(tmp_path / "out" / "points" / f"{p.id}.h5")
            assert series.source == "dem" and series.force.size == 212
        assert not list(tmp_path.glob("dragcell-point-*"))
        assert set(worker_tmp.iterdir()) == before  # and the workers removed theirs

    def test_the_cli_takes_a_scheduler_and_resumes(self, cluster, sweep_file, tmp_path, capsys):
        path = sweep_file(MODEL.format(point="model", rates="0.01, 0.02"))
        args = ["sweep", str(path), "--out", str(tmp_path / "out"), "--scheduler", cluster]
        assert main(args) == 0
        assert main(args) == 0
        assert "2 ok (2 done before)" in capsys.readouterr().out

    def test_a_dead_worker_has_its_task_rerun(self, cluster, sweep_file, tmp_path):
        sw = load_sweep(sweep_file(MODEL.format(point="sweep_points:die_once", rates="0.01, 0.02")))
        result = run_sweep(sw, tmp_path / "out", scheduler=cluster)
        assert (result.ok, result.failed) == (2, 0)
        assert len(list(tmp_path.glob("died-*"))) == 2

    def test_a_task_that_keeps_killing_workers_is_recorded_failed(
        self, cluster, sweep_file, tmp_path
    ):
        sw = load_sweep(
            sweep_file(MODEL.format(point="sweep_points:die_fast_drive", rates="0.01, 0.04"))
        )
        result = run_sweep(sw, tmp_path / "out", scheduler=cluster)
        assert result.failed_points == ("rate0.04_r0",)
        rows = {r["point"]: r for r in read_summary(tmp_path / "out" / "summary.csv")}
        assert rows["rate0.01_r0"]["status"] == "ok"
        assert "KilledWorker" in rows["rate0.04_r0"]["error"]

    def test_an_unreachable_scheduler_is_a_user_error(self):
        started = time.perf_counter()
        with pytest.raises(InputError, match="--scheduler tcp://127.0.0.1:9: cannot connect"):
            connect("tcp://127.0.0.1:9", timeout=1)
        assert time.perf_counter() - started < 20

    def test_a_bad_or_unreachable_address_is_refused_fast_and_leaves_nothing(
        self, tmp_path, sweep_file
    ):
        sw = load_sweep(sweep_file(MODEL.format(point="model", rates="0.01")))
        for address, match in (
            ("not a url", "not an address of the form tcp://HOST:PORT"),
            ("tcp://127.0.0.1:1", "cannot connect"),
        ):
            started = time.perf_counter()
            with pytest.raises(InputError, match=match):
                run_sweep(sw, tmp_path / "o", scheduler=address)
            # "a few seconds": the connect timeout is 5 s; the machine may be loaded
            assert time.perf_counter() - started < 15, address
            assert not (tmp_path / "o").exists(), address


class TestLocalClusterIsPrivate:
    def test_an_outside_client_cannot_run_code_and_there_is_no_dashboard(self, tmp_path):
        """Dask's protocol carries pickles: whoever reaches a local sweep's scheduler runs code
        in its workers.  An outsider on the same machine, without the cluster's certificates
        (plain TCP, or TLS with certificates of its own), is refused at the handshake."""
        from distributed import Client
        from distributed.security import Security

        from experiments.sweeps.workers import local_cluster

        with local_cluster(1, str(tmp_path)) as cluster:
            address = cluster.scheduler_address
            assert address.startswith("tls://127.0.0.1:")
            for outsider, security in (
                (address, Security.temporary()),
                (address.replace("tls://", "tcp://"), None),
            ):
                started = time.perf_counter()
                with pytest.raises(OSError):  # CommClosedError (an OSError) at the handshake
                    Client(outsider, timeout=5, security=security, set_as_default=False).run(
                        lambda: "ran"
                    )
                assert time.perf_counter() - started < 10  # a refusal, not a timeout
            with Client(cluster, set_as_default=False) as ours:  # the test could connect at all
                assert ours.submit(lambda: 41 + 1).result(timeout=60) == 42
            http = cluster.scheduler.http_server  # Dask always starts one: it must serve nothing
            assert http.address == "127.0.0.1" and http.port != 8787
            for route in ("/status", "/health", "/info/main/workers.html", "/json/identity.json"):
                with pytest.raises(urllib.error.HTTPError, match="404"):
                    urllib.request.urlopen(f"http://127.0.0.1:{http.port}{route}", timeout=5)


class TestWorkerInstalls:
    """Cluster workers must run the coordinator's code: installed from this clone."""

    def test_the_clusters_workers_run_this_code(self, cluster):
        from experiments.sweeps.workers import check_installs, installed_code

        with distributed.Client(cluster, set_as_default=False) as client:
            # earlier tests kill workers (not all are replaced): ask those that are there
            client.wait_for_workers(1, timeout=60)
            codes = client.run(installed_code)
        assert codes and set(codes.values()) == {installed_code()}
        check_installs(codes, installed_code(), cluster)  # no error

    def test_a_worker_without_dragcell_or_with_other_code_is_refused(self):
        from experiments.sweeps.workers import check_installs

        with pytest.raises(InputError, match="worker tcp://b:1 has no dragcell installed; install"):
            check_installs({"tcp://a:1": "c0de", "tcp://b:1": None}, "c0de", "tcp://h:8786")
        with pytest.raises(
            InputError, match=r"runs other dragcell code \(sources 0ld, here c0de\)"
        ):
            check_installs({"tcp://a:1": "0ld"}, "c0de", "tcp://h:8786")

    def test_the_digest_follows_the_source(self, tmp_path, monkeypatch):
        from experiments.sweeps import workers

        here = workers.installed_code()
        fake = tmp_path / "fake"
        for name in workers.PACKAGES:
            (fake / name).mkdir(parents=True)
            (fake / name / "__init__.py").write_text("")
        monkeypatch.syspath_prepend(str(fake))
        for name in workers.PACKAGES:
            monkeypatch.delitem(__import__("sys").modules, name, raising=False)
        import importlib

        importlib.invalidate_caches()
        other = workers.installed_code()
        assert other is not None and other != here
