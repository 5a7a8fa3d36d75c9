"""Sweeps on Dask: a small grid on 2 local workers, the store, errors, dead workers, resume.

The fast trials run on the LIPM with its ZMP at the small humanoid's support
edge: their outcome switches at the exact capture-point bound, which gives each
direction's ``max_recovered_all_below`` independently of the sweep machinery.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.metrics import exact_push_bound, standing_push_bounds
from udewalk.robots import load_robot
from udewalk.robots._data import robots_dir
from udewalk.sweeps import (
    ResultStore,
    SweepGrid,
    TrialSetup,
    identity,
    local_cluster,
    run_sweep,
    setup_key,
    sweep_summary,
)

# The test trials live in a module the worker processes import (they inherit sys.path).
sys.path.insert(0, str(Path(__file__).parent))
from _sweep_trials import dying_trial, raising_trial, set_marker  # noqa: E402

ROBOT = "small_humanoid"
DIRECTIONS = (0.0, 90.0, 180.0, 270.0)
FORCES = tuple(float(f) for f in range(0, 31, 3))


@pytest.fixture(scope="module")
def cluster():
    with local_cluster(2) as c:
        yield c


@pytest.fixture(scope="module")
def certificate(tmp_path_factory):
    """A self-signed certificate for 127.0.0.1 (its own CA), made with openssl."""
    if shutil.which("openssl") is None:
        pytest.skip("openssl not installed")
    folder = tmp_path_factory.mktemp("tls")
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
         "-keyout", str(folder / "key.pem"), "-out", str(folder / "cert.pem"),
         "-subj", "/CN=localhost", "-addext", "subjectAltName=IP:127.0.0.1"],
        check=True, capture_output=True, timeout=60,
    )  # fmt: skip
    return folder / "cert.pem", folder / "key.pem"


def _grid(**axes):
    return SweepGrid(robot=(ROBOT,), plant=("lipm",), **axes)


def test_small_sweep_on_two_workers_matches_exact_bound(cluster, tmp_path):
    grid = _grid(controller=("sfc", "dcm-pi"), direction_deg=DIRECTIONS, force=FORCES)
    store = ResultStore(tmp_path / "store")
    run = run_sweep(grid.setups(), store, scheduler=cluster.scheduler_address)
    n = 2 * len(DIRECTIONS) * len(FORCES)
    assert (run.trials_total, run.trials_run, run.trials_reused, run.trials_failed) == (n, n, 0, 0)
    assert run.workers == 2
    assert run.scheduler.startswith("tcp://127.0.0.1:")
    summary = sweep_summary(store, grid.setups(), tmp_path)
    robot = load_robot(ROBOT)
    assert len(summary["groups"]) == 2
    for group in summary["groups"]:
        assert (tmp_path / group["plot"]).stat().st_size > 10_000
        for row in group["directions"]:
            # Independently: the bound of this direction, and the largest grid force below it.
            b = standing_push_bounds(robot, row["direction_deg"], 0.1)
            exact = exact_push_bound(b.mass, b.com_height, b.edge_distance, 0.1, b.push_height)
            np.testing.assert_allclose(row["exact_bound"], exact, rtol=1e-12)
            assert 6.0 < exact < 27.0  # inside the grid, away from its ends
            assert row["max_recovered_all_below"] == max(f for f in FORCES if f < exact)
            assert row["first_failure"]["force"] == min(f for f in FORCES if f > exact)
            assert row["first_failure"]["outcome"] == "fell"
    # A rerun finds everything in the store and starts no cluster.
    again = run_sweep(grid.setups(), store, scheduler="tcp://127.0.0.1:1")
    assert (again.trials_run, again.trials_reused, again.workers) == (0, n, 0)


def test_local_cluster_listens_on_localhost_only(cluster):
    from distributed import Client

    with Client(cluster) as client:
        info = client.scheduler_info()
    assert info["address"].startswith("tcp://127.0.0.1:")
    assert len(info["workers"]) == 2
    assert all(w.startswith("tcp://127.0.0.1:") for w in info["workers"])
    assert all(w["nthreads"] == 1 for w in info["workers"].values())
    # Every socket listening in the cluster's processes (this one: the scheduler and
    # its HTTP server; the nannies and workers below it) is bound to 127.0.0.1.
    import psutil

    me = psutil.Process()
    listening = [
        c.laddr
        for p in [me, *me.children(recursive=True)]
        for c in p.net_connections(kind="inet")
        if c.status == psutil.CONN_LISTEN
    ]
    assert len(listening) >= 5  # scheduler, its HTTP server, 2 nannies, 2 workers
    assert {a.ip for a in listening} == {"127.0.0.1"}, listening


def test_sweep_on_a_tls_cluster_with_a_security_file(certificate, tmp_path):
    """--scheduler tls://...: the same sweep with Dask's TLS settings from a config file."""
    from distributed import Security

    from udewalk.sweeps import load_security

    cert, key = (str(p) for p in certificate)
    server = Security(
        tls_ca_file=cert, tls_scheduler_cert=cert, tls_scheduler_key=key,
        tls_worker_cert=cert, tls_worker_key=key, tls_client_cert=cert, tls_client_key=key,
        require_encryption=True,
    )  # fmt: skip
    config = tmp_path / "security.yaml"
    config.write_text(
        "distributed:\n  comm:\n    require-encryption: true\n    tls:\n"
        f"      ca-file: {cert}\n      client:\n        cert: {cert}\n        key: {key}\n"
    )
    setups = _grid(direction_deg=(0.0,), force=(0.0, 30.0)).setups()
    with local_cluster(1, protocol="tls://", security=server) as tls_cluster:
        address = tls_cluster.scheduler_address
        assert address.startswith("tls://127.0.0.1:")
        store = ResultStore(tmp_path / "store")
        run = run_sweep(setups, store, scheduler=address, security=load_security(config))
        assert (run.trials_run, run.trials_failed, run.scheduler) == (2, 0, address)
        assert {r["force"]: r["outcome"] for r in store.rows()} == {0.0: "recovered", 30.0: "fell"}
        # Without the certificates the scheduler cannot be reached.
        with pytest.raises(InvalidParameterError, match="needs TLS settings"):
            run_sweep(setups, ResultStore(tmp_path / "other"), scheduler=address)
    with pytest.raises(InvalidParameterError, match="cannot be reached"):
        run_sweep(
            setups,
            ResultStore(tmp_path / "other"),
            scheduler=address,  # closed now
            security=load_security(config),
            connect_timeout=1,
        )
    with pytest.raises(InvalidParameterError, match="security"):
        load_security(tmp_path / "missing.yaml")


def test_raising_trial_is_stored_as_error_and_not_rerun(cluster, tmp_path):
    grid = _grid(direction_deg=(0.0,), force=(0.0, 3.0, 6.0, 9.0))
    store = ResultStore(tmp_path)
    run = run_sweep(grid.setups(), store, scheduler=cluster.scheduler_address, trial=raising_trial)
    assert (run.trials_run, run.trials_failed, run.trials_failed_run) == (4, 1, 1)
    rows = {r["force"]: r for r in store.rows()}
    assert rows[6.0]["outcome"] == "error"
    assert rows[6.0]["error"] == "RuntimeError: constructed failure at 6 N"
    assert rows[3.0]["outcome"] == "recovered" and rows[3.0]["error"] is None
    again = run_sweep(grid.setups(), store, scheduler=cluster.scheduler_address)
    assert (again.trials_run, again.trials_failed) == (0, 1)
    retried = run_sweep(
        grid.setups(), store, scheduler=cluster.scheduler_address, retry_errors=True
    )
    assert (retried.trials_run, retried.trials_failed) == (1, 0)
    assert {r["force"]: r["outcome"] for r in store.rows()}[6.0] == "recovered"


def test_dead_worker_has_its_trial_rerun(cluster, tmp_path):
    from distributed import Client

    marker = tmp_path / "died"
    with Client(cluster) as client:  # the workers need the marker's path
        client.run(set_marker, marker)
    grid = _grid(direction_deg=(0.0,), force=(0.0, 3.0, 6.0))
    store = ResultStore(tmp_path / "store")
    run = run_sweep(grid.setups(), store, scheduler=cluster.scheduler_address, trial=dying_trial)
    assert marker.exists(), store.rows()  # a worker did die
    assert (run.trials_run, run.trials_failed) == (3, 0)
    rows = {r["force"]: r for r in store.rows()}
    assert rows[3.0]["outcome"] == "recovered"
    assert rows[3.0]["worker"].split(":")[-1] != marker.read_text()  # another process ran it
    deadline = time.monotonic() + 30
    with Client(cluster) as client:  # the nanny restarts the dead worker
        while len(client.scheduler_info()["workers"]) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert len(client.scheduler_info()["workers"]) == 2


def test_store_schema_plain_columns_and_key(cluster, tmp_path):
    setups = _grid(direction_deg=(45.0,), force=(0.0, 12.0)).setups()
    store = ResultStore(tmp_path)
    run_sweep(setups, store, scheduler=cluster.scheduler_address)
    table = pq.read_table(store.compacted)
    types = {f.name: str(f.type) for f in table.schema}
    assert set(types.values()) <= {"bool", "double", "string", "null"}
    for name, kind in {
        "key": "string",
        "robot": "string",
        "controller": "string",
        "stepping": "string",
        "phase": "string",
        "direction_deg": "double",
        "force": "double",
        "duration": "double",
        "body": "string",
        "plant": "string",
        "robot_sha256": "string",
        "udewalk_version": "string",
        "outcome": "string",
        "wall_s": "double",
        "worker": "string",
        "bound_exact": "double",
        "metric.final_dcm_to_edge_m": "double",
        "udewalk_source_sha256": "string",
    }.items():
        assert types[name] == kind, name
    assert table.num_rows == 2 and not list(store.parts.glob("*.parquet"))  # compacted
    for row in table.to_pylist():
        setup = TrialSetup.from_dict(
            {k: row[k] for k in TrialSetup.__dataclass_fields__}  # the setup columns
        )
        assert row["key"] == setup_key(setup)
        assert {k: row[k] for k in identity(setup)} == identity(setup)
    # The key covers the robot spec's contents: the same spec edited is another trial.
    spec = tmp_path / "robot.toml"
    text = (robots_dir() / f"{ROBOT}.toml").read_text()
    urdf = robots_dir() / "small_humanoid.urdf"
    text = text.replace('file = "small_humanoid.urdf"', f'file = "{urdf}"')
    spec.write_text(text)
    k1 = setup_key(TrialSetup(robot=str(spec), plant="lipm"))
    spec2 = tmp_path / "robot2.toml"
    spec2.write_text(text + "\n# edited\n")
    assert k1 != setup_key(TrialSetup(robot=str(spec2), plant="lipm"))
    zero, minus_zero = TrialSetup(robot=ROBOT, force=0), TrialSetup(robot=ROBOT, force=-0.0)
    assert setup_key(zero) == setup_key(minus_zero)


def test_store_refuses_a_non_plain_column(tmp_path):
    import pyarrow as pa

    store = ResultStore(tmp_path)
    store.parts.mkdir()
    table = pa.table({"key": ["a" * 64], "blob": pa.array([b"\x80\x04"], type=pa.binary())})
    pq.write_table(table, store.parts / f"{'a' * 64}.parquet")
    with pytest.raises(InvalidParameterError, match="blob"):
        store.rows()


def test_grid_refuses_unknown_stepping_and_lipm_walking():
    with pytest.raises(InvalidParameterError, match="stepping"):
        SweepGrid(robot=(ROBOT,), stepping=("maybe",))
    with pytest.raises(InvalidParameterError, match="does not step"):
        SweepGrid(robot=(ROBOT,), plant=("lipm",), stepping=("on",))
    with pytest.raises(InvalidParameterError, match="lipm plant"):
        SweepGrid(robot=(ROBOT,), plant=("lipm",), phase=("walking",))


def test_stepping_reaches_the_push_trial():
    from udewalk.sweeps.trial import push_setup

    assert push_setup(TrialSetup(robot=ROBOT, stepping="off")).stepping is False
    assert push_setup(TrialSetup(robot=ROBOT, stepping="on")).stepping is True


def test_grid_from_toml_with_a_force_range(tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text(
        '[sweep]\nrobot = "small_humanoid"\ncontroller = ["sfc", "dcm-pi"]\n'
        'direction_deg = [0, 90]\nforce = {start = 0, stop = 40, step = 20}\nplant = "lipm"\n'
    )
    setups = SweepGrid.from_toml(path).setups()
    assert len(setups) == 2 * 2 * 3
    assert sorted({s.force for s in setups}) == [0.0, 20.0, 40.0]
    path.write_text('[sweep]\nrobot = "x"\nforces = [1]\n')
    with pytest.raises(InvalidParameterError, match="forces"):
        SweepGrid.from_toml(path)


SCRIPT = Path(__file__).with_name("_slow_sweep.py")


def test_resume_after_killing_the_client(tmp_path):
    """Kill the client mid-sweep (SIGKILL); the rerun redoes only the trials not stored."""
    n, store_dir = 30, tmp_path / "store"
    cmd = [sys.executable, str(SCRIPT), str(store_dir), str(n), "0.25"]
    proc = subprocess.Popen(
        cmd, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if len(ResultStore(store_dir).keys()) >= n // 3:  # finished parts, not temporaries
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the sweep ended before it could be killed"
        proc.kill()  # the client only: its workers notice and exit
        proc.wait(30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    stored = len(ResultStore(store_dir).keys())
    assert n // 3 <= stored < n
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=True)
    run, reused = (int(x) for x in out.stdout.split())
    assert (run, reused) == (n - stored, stored)  # not one finished trial redone
    rows = ResultStore(store_dir).rows()
    assert len(rows) == n and len({r["key"] for r in rows}) == n
    assert sorted(r["force"] for r in rows) == [float(f) for f in range(n)]


def test_cli_sweep_json_and_report(tmp_path):
    out = tmp_path / "sweep"
    base = [sys.executable, "-c", "import sys; from udewalk.cli import main; sys.exit(main())"]
    base.append("sweep")
    args = ["--robot", ROBOT, "--plant", "lipm", "--direction", "0", "180"]
    args += ["--force", "0", "10", "20", "--workers", "2", "--out", str(out), "--json"]
    first = subprocess.run(base + args, capture_output=True, text=True, timeout=180)
    assert first.returncode == 0, first.stderr
    summary = json.loads(first.stdout)
    assert (summary["trials_total"], summary["trials_run"], summary["trials_reused"]) == (6, 6, 0)
    assert summary["trials_failed"] == 0 and summary["store"] == str(out / "store")
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["outcome"] == "completed" and on_disk["trials_total"] == 6
    (out / on_disk["files"][0]).unlink()
    report = subprocess.run(
        base + ["--report", str(out), "--json"], capture_output=True, text=True, timeout=120
    )
    assert report.returncode == 0, report.stderr
    redrawn = json.loads(report.stdout)
    assert redrawn["trials_total"] == 6 and redrawn["trials_run"] == 0
    assert redrawn["groups"] == summary["groups"]
    assert (out / on_disk["files"][0]).is_file()
    bad = subprocess.run(
        base + ["--robot", ROBOT, "--plant", "lipm", "--stepping", "on", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2 and "stepping" in bad.stderr


@pytest.mark.slow
def test_mujoco_sweep_of_the_small_humanoid(cluster, tmp_path):
    """The real push trial on 2 workers: a 0 N push is recovered by every controller."""
    grid = SweepGrid(
        robot=(ROBOT,), controller=("sfc", "ude-sfc", "dcm-pi"), direction_deg=(0.0,),
        force=(0.0, 8.0),
    )  # fmt: skip
    stepping = SweepGrid(robot=(ROBOT,), stepping=("on",), direction_deg=(0.0,), force=(8.0,))
    store = ResultStore(tmp_path)
    run = run_sweep(grid.setups() + stepping.setups(), store, scheduler=cluster.scheduler_address)
    assert (run.trials_run, run.trials_failed) == (7, 0)
    rows = store.rows()
    # The stepping column says what the trial ran: the push trial's own summary agrees.
    assert all(r["metric.stepping.enabled"] is (r["stepping"] == "on") for r in rows)
    assert all(r["outcome"] == "recovered" for r in rows if r["force"] == 0.0)
    assert all(r["outcome"] in {"recovered", "fell", "not_settled", "qp_failed"} for r in rows)
    assert all(r["bound_exact"] > 8.0 for r in rows)


def test_client_retried_when_its_io_loop_starts_late(monkeypatch):
    """distributed's 10-s IO-loop start wait failing once does not fail the sweep's client."""
    from udewalk.sweeps import runner

    calls = []

    class FlakyClient:
        def __init__(self, address, **kwargs):
            calls.append(address)
            if len(calls) == 1:
                raise AssertionError

    class FakeDistributed:
        Client = FlakyClient

    client = runner._new_client(FakeDistributed, "tcp://127.0.0.1:1")
    assert isinstance(client, FlakyClient)
    assert calls == ["tcp://127.0.0.1:1"] * 2

    class DeadClient:
        def __init__(self, address, **kwargs):
            raise AssertionError

    class DeadDistributed:
        Client = DeadClient

    with pytest.raises(AssertionError):
        runner._new_client(DeadDistributed, "tcp://127.0.0.1:1")
