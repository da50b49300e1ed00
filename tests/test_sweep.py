"""basalseis.regimes.sweep: many runs as dask.distributed tasks into one store.

The DEM runs are tiny: an 8 d x 8 d x 10 d shear cell of soft grains (kn = 3e4 N/m,
dt_factor 10, V = 1 m/s under 500 Pa, one steady-state block), recorded for 2 ms at 10 kHz,
takes about 3 s on one core; that is all the physics here, and none of it is checked (the
scene tests do that).  What is checked is the bookkeeping: a 4-run sweep killed halfway
finishes only its missing runs when run again, a run killed after a checkpoint resumes from
it (bit for bit), a killed worker's run is rescheduled, failures are reported, sweep files
are validated.  Tests that need no real record use a stand-in for simulate() on an
in-process cluster.
"""
import inspect
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

distributed = pytest.importorskip("distributed")

import basalseis  # noqa: E402
from basalseis import Material, schemas, scenes  # noqa: E402
from basalseis.scenes import simulation
from basalseis.regimes import sweep as sweeps  # noqa: E402
from basalseis.cli import main  # noqa: E402
from basalseis.errors import SimulationError  # noqa: E402

pytestmark = [pytest.mark.filterwarnings("ignore::basalseis.scenes.SmallDomainWarning"),
              pytest.mark.filterwarnings("ignore::basalseis.scenes.simulation.SteadyStateWarning")]

RECORD = {"duration": 0.002, "sampling_rate": 10e3, "max_blocks": 1}
SWEEP_FILE = """
store = "store"
duration = 0.002
sampling_rate = 10e3
max_blocks = 1

[grid]
seed = [0, 1, 2, 3]

[grid.base]
kind = "shear_cell"
size = [8, 8]
height = 10
wall_velocity = 1.0
pressure = 500.0
dt_factor = 10

[grid.base.material]
kn = 3e4
"""


def _cell(seed=0, **extra):
    """The tiny shear cell of the module doc (the one SWEEP_FILE's grid spans)."""
    params = {"size": (8, 8), "height": 10, "wall_velocity": 1.0, "pressure": 500.0,
              "dt_factor": 10, "material": Material(0.005, 1050.0, kn=3e4), "seed": seed}
    params.update(extra)
    return scenes.shear_cell(**params)


def _finished(store):
    return sorted(p.name for p in Path(store).glob("*.nc") if not p.name.endswith(sweeps.PARTIAL))


def _leftovers(store):
    return sorted(p.name for p in Path(store).iterdir() if ".partial." in p.name)


@pytest.fixture(scope="module")
def inprocess():
    """A one-thread cluster inside the test process (so monkeypatching reaches its tasks)."""
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=1,
                            dashboard_address=":0") as client:
        yield client


# --------------------------------------------------------------------------
# The check: a 4-run sweep, killed halfway, rerun
# --------------------------------------------------------------------------
def test_killed_sweep_reruns_only_the_missing_runs(tmp_path, monkeypatch):
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP_FILE)
    store = tmp_path / "store"
    ids = [sweeps.run_id(_cell(s), **RECORD) for s in range(4)]
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    log = open(tmp_path / "log.txt", "w")
    proc = subprocess.Popen([sys.executable, "-m", "basalseis.cli", "sweep", str(path),
                             "--workers", "2", "--no-progress"], env=env, stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 300
        while len(_finished(store)) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:  # kill the driver, its scheduler and both workers: the whole process group
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        log.close()
    assert proc.returncode == -signal.SIGKILL, (tmp_path / "log.txt").read_text()[-3000:]
    for _ in range(100):  # the workers die with the group; wait until none is left
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        pytest.fail("processes of the killed sweep survived")
    before = _finished(store)
    assert 2 <= len(before) < 4  # two workers: the next two runs were under way
    state = dict(zip(*(sweeps.index(store)[k].values for k in ("run", "status"))))
    assert set(state) == set(ids)
    assert {state[rid] for rid in ids if rid + ".nc" not in before} <= {"partial", "pending"}

    runs = basalseis.regimes.sweep.sweep(**sweeps.read_sweep(path), n_workers=2, progress=False)
    assert list(runs["run"].values) == ids
    status = dict(zip(runs["run"].values, runs["status"].values))
    for rid in ids:  # "resumed" only if killed between the checkpoint and the rename
        expected = {"skipped"} if rid + ".nc" in before else {"ran", "resumed"}
        assert status[rid] in expected, status
    assert _finished(store) == sorted(rid + ".nc" for rid in ids)
    assert _leftovers(store) == []
    assert list(runs["seed"].values) == [0, 1, 2, 3]
    assert runs["wall_velocity"].attrs["units"] == "m s-1"
    assert np.all(runs["samples"].values == 20)

    # a third time there is nothing to do, and no cluster is started for it
    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started for a finished sweep")

    with monkeypatch.context() as patch:
        patch.setattr(sweeps, "_connect", no_cluster)
        again = basalseis.regimes.sweep.sweep(**sweeps.read_sweep(path), progress=False)
    assert set(again["status"].values) == {"skipped"}
    np.testing.assert_array_equal(again["mu_w"].values, runs["mu_w"].values)

    manifest = json.loads((store / sweeps.MANIFEST).read_text())
    assert list(manifest["runs"]) == ids
    assert all(entry["status"] == "finished" for entry in manifest["runs"].values())
    # the manifest's scenes are scene-file documents: they rebuild the scenes
    from basalseis.scenes.scenefile import scene_from_dict

    assert scene_from_dict(manifest["runs"][ids[2]]["scene"]) == _cell(2)

    combined = sweeps.open_runs(store, combine=True)
    assert combined.sizes["run"] == 4 and combined.sizes["time"] == 20
    assert list(combined["seed"].values) == [0, 1, 2, 3]
    np.testing.assert_allclose(combined["mu_w"].values, runs["mu_w"].values)
    each = sweeps.open_runs(store)
    assert list(each) == ids
    for rid, ds in each.items():
        schemas.validate_dataset(ds)
        assert ds.attrs["run"] == rid and "mu_w" in ds.attrs
        ds.close()


# --------------------------------------------------------------------------
# Resuming from a checkpoint; a killed worker
# --------------------------------------------------------------------------
def test_unfinished_run_resumes_from_its_checkpoint(tmp_path, inprocess):
    scene = _cell(0)
    rid = sweeps.run_id(scene, **RECORD)
    store = tmp_path / "store"
    store.mkdir()
    # what a run killed after its first chunk (of 1 ms) leaves: the record's first 10
    # samples and the checkpoint written after them (a record's attributes do not hold its
    # duration, so the 1-ms run's file is the 2-ms run's first chunk)
    partial = store / (rid + sweeps.PARTIAL)
    simulation.simulate(scene, duration=0.001, sampling_rate=10e3, max_blocks=1, out=partial)
    assert sweeps.plan([scene], store, **RECORD)["status"].values.tolist() == ["partial"]

    runs = sweeps.sweep([scene], store, client=inprocess, chunk_duration=0.001, progress=False,
                        **RECORD)
    assert runs["status"].values.tolist() == ["resumed"]
    assert inprocess.status == "running"  # the caller's client is left open
    assert _leftovers(store) == [] and _finished(store) == [rid + ".nc"]
    reference = simulation.simulate(scene, **RECORD)  # uninterrupted, same thread count
    with xr.open_dataset(store / (rid + ".nc")) as resumed:
        for name in ("force_instant", "force_mean", "force_tiles", "top_plate_height"):
            np.testing.assert_array_equal(resumed[name].values, reference[name].values)


def test_a_finished_runs_leftover_checkpoints_are_cleared(tmp_path, inprocess):
    """Killed between the rename of its record and the deletion of its checkpoints, a run
    is finished with checkpoints beside it: the next sweep skips it and deletes them."""
    scene = _cell(2)
    store = tmp_path / "store"
    runs = sweeps.sweep([scene], store, client=inprocess, progress=False, **RECORD)
    rid = runs["run"].values[0]
    final, partial, checkpoint = sweeps._paths(store, rid)
    checkpoint.write_bytes(b"left by a kill")
    sweeps._runup_path(partial).write_bytes(b"left by a kill")
    before = final.read_bytes()
    again = sweeps.sweep([scene], store, client=inprocess, progress=False, **RECORD)
    assert again["status"].values.tolist() == ["skipped"]
    assert _leftovers(store) == [] and final.read_bytes() == before


def test_a_killed_workers_run_is_retried(tmp_path):
    scene = _cell(1)
    record = {**RECORD, "duration": 0.05}  # 10 chunks of 5 ms, a checkpoint after each
    rid = sweeps.run_id(scene, **record)
    store = tmp_path / "store"
    _, partial, checkpoint = sweeps._paths(store, rid)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  env=sweeps.WORKER_ENV, dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        (pid,) = client.run(os.getpid).values()
        out = {}

        def run():
            try:
                out["runs"] = sweeps.sweep([scene], store, client=client, chunk_duration=0.005,
                                           progress=False, **record)
            except BaseException as exc:  # reported below
                out["error"] = exc

        thread = threading.Thread(target=run)
        thread.start()
        deadline = time.monotonic() + 120
        while not checkpoint.exists() and thread.is_alive() and time.monotonic() < deadline:
            time.sleep(0.01)
        assert checkpoint.exists() and not (store / (rid + ".nc")).exists(), out
        os.kill(pid, signal.SIGKILL)  # mid-record, a checkpoint on disk
        thread.join(180)
        assert not thread.is_alive()
        (new_pid,) = client.run(os.getpid).values()
    assert "error" not in out, out.get("error")
    assert new_pid != pid  # the nanny started a new worker, and the run went there
    assert out["runs"]["status"].values.tolist() == ["resumed"]
    assert out["runs"]["samples"].values.tolist() == [500]
    assert _finished(store) == [rid + ".nc"] and _leftovers(store) == []


# --------------------------------------------------------------------------
# Failures and retries, with a stand-in for simulate()
# --------------------------------------------------------------------------
class _FakeSimulate:
    """Writes a 3-sample record to ``out``; raises for the scenes told to."""

    __signature__ = inspect.signature(simulation.simulate)  # sweep reads the options from it

    def __init__(self, blow_up=(), flaky=()):
        self.blow_up, self.flaky, self.calls = set(blow_up), set(flaky), []

    def __call__(self, scene, duration, sampling_rate, out=None, resume=False, **options):
        self.calls.append(scene.seed)
        if scene.seed in self.blow_up:
            raise SimulationError(f"seed {scene.seed} blew up")
        if scene.seed in self.flaky:
            self.flaky.discard(scene.seed)
            raise RuntimeError("lost the file system for a moment")
        ds = xr.Dataset({"force_x": ("time", np.full(3, 1.0)),
                         "force_y": ("time", np.full(3, 4.0)),
                         "wall_contacts": ("time", np.zeros(3))}, attrs={"steady": 1})
        ds.to_netcdf(out)
        ds.attrs["mu_w"] = 0.25
        return ds


def test_a_second_attempt_on_a_run_waits_for_the_first(tmp_path):
    """Two sweeps on one store: while one attempt holds the run's lock (here this
    test, as another process would), a second waits and writes nothing; when the
    first has finished the run, the second reports it skipped.  Once the lock is
    free and no record exists, an attempt records the run."""
    import fcntl

    scene = _cell(0)
    rid = sweeps.run_id(scene, **RECORD)
    store = tmp_path / "store"
    store.mkdir()
    final = store / (rid + ".nc")
    options = {"max_blocks": 1}
    result = {}

    def attempt():
        result.update(sweeps._execute(scene, os.fspath(final), RECORD["duration"],
                                      RECORD["sampling_rate"], options))

    with open(store / (rid + ".lock"), "a") as held:
        fcntl.flock(held.fileno(), fcntl.LOCK_EX)
        waiting = threading.Thread(target=attempt)
        waiting.start()
        time.sleep(1.0)
        assert waiting.is_alive() and _leftovers(store) == []
        final.write_bytes(b"")  # the first attempt's finished record
        fcntl.flock(held.fileno(), fcntl.LOCK_UN)
    waiting.join(timeout=30)
    assert not waiting.is_alive() and result["status"] == "skipped"
    final.unlink()
    attempt()
    assert result["status"] == "ran" and _finished(store) == [rid + ".nc"]
    assert _leftovers(store) == []


def test_failed_runs_are_reported_and_rerun(tmp_path, inprocess, monkeypatch):
    fake = _FakeSimulate(blow_up={1})
    monkeypatch.setattr(simulation, "simulate", fake)
    cells = [_cell(0), _cell(1)]
    store = tmp_path / "store"
    with pytest.raises(sweeps.SweepError, match="1 of 2 runs failed") as info:
        sweeps.sweep(cells, store, client=inprocess, retries=3, progress=False, **RECORD)
    assert sorted(fake.calls) == [0, 1]  # a SimulationError is not retried
    status = info.value.index["status"].values.tolist()
    assert status == ["ran", "failed"]
    assert info.value.index["mu_w"].values[0] == 0.25
    failed = str(info.value.index["run"].values[1])
    manifest = json.loads((store / sweeps.MANIFEST).read_text())
    assert "seed 1 blew up" in manifest["runs"][failed]["error"]
    assert sweeps.index(store)["status"].values.tolist() == ["finished", "failed"]
    with pytest.warns(RuntimeWarning, match="not finished"):
        assert len(sweeps.open_runs(store)) == 1

    fake.blow_up.clear()
    runs = sweeps.sweep(cells, store, client=inprocess, progress=False, **RECORD)
    assert runs["status"].values.tolist() == ["skipped", "ran"]
    assert "error" not in json.loads((store / sweeps.MANIFEST).read_text())["runs"][failed]

    with pytest.warns(RuntimeWarning, match="1 of 1 runs failed"):
        fake.blow_up.add(2)
        runs = sweeps.sweep([_cell(2)], store, client=inprocess, errors="warn", progress=False,
                            **RECORD)
    assert runs["status"].values.tolist() == ["failed"]


def test_a_task_that_raises_is_retried(tmp_path, inprocess, monkeypatch):
    fake = _FakeSimulate(flaky={0})
    monkeypatch.setattr(simulation, "simulate", fake)
    runs = sweeps.sweep([_cell(0)], tmp_path / "a", client=inprocess, retries=1, progress=False,
                        **RECORD)
    assert runs["status"].values.tolist() == ["ran"] and fake.calls == [0, 0]
    fake.flaky.add(0)
    with pytest.raises(sweeps.SweepError, match="RuntimeError: lost the file system"):
        sweeps.sweep([_cell(0)], tmp_path / "b", client=inprocess, retries=0, progress=False,
                     **RECORD)


def test_without_dask_a_sweep_says_what_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ImportError, match=r"basalseis\[sweep\]"):
        sweeps.sweep([_cell(0)], tmp_path, **RECORD)
    assert sweeps.plan([_cell(0)], tmp_path, **RECORD)["status"].values.tolist() == ["pending"]


# --------------------------------------------------------------------------
# Run ids, arguments, the store's states
# --------------------------------------------------------------------------
def test_run_ids_are_stable_and_name_the_record():
    rid = sweeps.run_id(_cell(0), **RECORD)
    record = sweeps._record_options({"max_blocks": 1})
    # a dry cell hashes without its fluid (None), a free plate without its absorber (0):
    # ids from before scenes held fluids or plates absorbers stand
    dry = {k: v for k, v in _cell(0).to_dict().items() if k not in ("fluid", "plate_absorber")}
    assert rid == "shear_cell-v1-p500-s0-" + sweeps._digest(  # the rate is hashed under its old name
        {"scene": dry, "duration": 0.002, "sample_rate": 10e3, "options": record})
    # pinned: a change of the hashing would make every existing store run again (a change
    # of a scene default changes the ids too, as it should: the records change)
    assert sweeps._digest({"scene": {"kind": "shear_cell", "size": [8, 8], "seed": 0,
                                     "material": {"kn": 3e4}, "flag": True, "none": None},
                           "duration": 0.002, "options": {"sampling": "mean"}}) == PINNED
    assert sweeps._digest({"a": [1, 2.0], "b": 3}) == sweeps._digest({"b": 3.0, "a": [1.0, 2]})
    assert sweeps.run_id(_cell(0, wall_velocity=1, pressure=500), duration=0.002,
                         sampling_rate=10000, max_blocks=1, sampling="instantaneous") == rid
    assert sweeps.run_id(_cell(0), chunk_duration=0.001, **RECORD) == rid
    assert sweeps.run_id(_cell(0), rheology=False, rheology_interval=1.0, **RECORD) == rid
    assert sweeps.run_id(_cell(0), min_blocks=1, **RECORD) == rid  # the default: ids from before it stand
    others = {sweeps.run_id(_cell(1), **RECORD),
              sweeps.run_id(_cell(0), **{**RECORD, "duration": 0.003}),
              sweeps.run_id(_cell(0), **{**RECORD, "sampling_rate": 20e3}),
              sweeps.run_id(_cell(0), sampling="mean", **RECORD),
              sweeps.run_id(_cell(0), rheology=True, **RECORD),
              sweeps.run_id(_cell(0, plate_absorber=0.2), **RECORD),
              sweeps.run_id(_cell(0, material=Material(0.005, 1050.0, kn=3e4, friction=0.3)),
                            **RECORD),
              sweeps.run_id(_cell(0), **{**RECORD, "max_blocks": 2}),
              sweeps.run_id(_cell(0), **{**RECORD, "max_blocks": 2, "min_blocks": 2}),
              sweeps.run_id(_cell(0, fluid=basalseis.Fluid.preset("water")), **RECORD)}
    assert len(others) == 10 and rid not in others
    chute = scenes.inclined_chute(size=(8, 8), height=20, angle=22.5, seed=3)
    assert sweeps.run_id(chute).startswith("inclined_chute-a22.5-s3-")


#: _digest of the document in test_run_ids_are_stable_and_name_the_record
PINNED = "8827ad4ce0"


def test_a_stored_run_keeps_its_id():
    """The whole id of a run in a store made on 2026-12-21 (the cell-size study's first dt check):
    a new simulate keyword (such as ``overwrite``, which changes files, not the record) or any
    other change to what is hashed would make every existing store run again."""
    cell = scenes.shear_cell(diameter=0.005, size=(8, 8), height=10, tiles=(4, 4), wall_velocity=0.138, seed=0,
                             dt_factor=50.0, pressure=2000.0,
                             material=Material(0.005, 1050.0, restitution=0.6, friction=0.53))
    assert sweeps.run_id(cell, 0.5, 100e3, sampling="instantaneous", min_blocks=2, max_blocks=8,
                         rheology=True) == "shear_cell-v0.138-p2000-s0-4ecb82f8ab"
    with pytest.raises(TypeError, match="overwrite"):
        sweeps.run_id(cell, 0.5, 100e3, overwrite=True)


@pytest.mark.parametrize("call, error, match", [
    (lambda s: sweeps.sweep([_cell(0)], s, bogus=1, **RECORD), TypeError, "bogus"),
    (lambda s: sweeps.sweep([_cell(0)], s, errors="ignore", **RECORD), ValueError, "errors"),
    (lambda s: sweeps.sweep([_cell(0)], s, retries=-1, **RECORD), ValueError, "retries"),
    (lambda s: sweeps.sweep([_cell(0)], s, n_workers=0, **RECORD), ValueError, "n_workers"),
    (lambda s: sweeps.sweep([], s, **RECORD), ValueError, "empty"),
    (lambda s: sweeps.sweep([_cell(0), "cell.toml"], s, **RECORD), TypeError, r"scenes\[1\]"),
    (lambda s: sweeps.sweep([_cell(0)], s, duration=0.0), ValueError, "duration"),
    (lambda s: sweeps.sweep([_cell(0)], s, duration=1e-5, sampling_rate=10e3), ValueError,
     "no sample"),
])
def test_bad_arguments_fail_before_anything_runs(tmp_path, call, error, match):
    with pytest.raises(error, match=match):
        call(tmp_path / "store")
    assert not (tmp_path / "store").exists()


def test_plan_and_index_read_the_state_from_the_files(tmp_path):
    cells = [_cell(s) for s in range(3)] + [_cell(0)]  # the same scene twice is one run
    store = tmp_path / "store"
    ids = [sweeps.run_id(c, **RECORD) for c in cells[:3]]
    store.mkdir()
    (store / (ids[1] + sweeps.PARTIAL + ".checkpoint.npz")).write_bytes(b"")
    (store / (ids[2] + sweeps.PARTIAL + ".runup.npz")).write_bytes(b"")  # killed in its run-up
    table = sweeps.plan(cells, store, **RECORD)
    assert list(table["run"].values) == ids
    assert table["status"].values.tolist() == ["pending", "partial", "partial"]
    assert table["path"].values[0] == str(store.resolve() / (ids[0] + ".nc"))
    assert table["size_x"].attrs == {"units": "1",
                                     "long_name": "domain size along x in grain diameters"}
    assert table["material_kn"].attrs["units"] == "N m-1"
    assert table["duration"].attrs["units"] == "s"
    with pytest.raises(FileNotFoundError, match="manifest"):
        sweeps.index(store)


# --------------------------------------------------------------------------
# Sweep files and the command line
# --------------------------------------------------------------------------
def test_sweep_schema_is_valid_2020_12():
    from jsonschema import Draft202012Validator

    Draft202012Validator.check_schema(schemas.load("sweep"))


def test_read_sweep_scenes_grid_and_files(tmp_path):
    (tmp_path / "cell.toml").write_text('kind = "shear_cell"\nsize = [8, 8]\nheight = 10\n'
                                        'pressure = 500.0\n[material]\nkn = 3e4\n'
                                        '[run]\nduration = 5.0\n')
    path = tmp_path / "sub" / "s.toml"
    path.parent.mkdir()
    path.write_text("""
        store = "../runs"
        duration = 0.002
        sampling_rate = 10e3
        retries = 1
        scenes = ["../cell.toml", {file = "../cell.toml", seed = 7, material = {friction = 0.3}},
                  {kind = "inclined_chute", size = [8, 8], height = 20, angle = 22.0}]
        [grid]
        base = "../cell.toml"
        wall_velocity = [1.0, 2.0]
        [grid.material]
        restitution = [0.5, 0.9]
    """)
    read = sweeps.read_sweep(path)
    assert read["store"] == str(tmp_path / "sub" / ".." / "runs")
    assert {k: v for k, v in read.items() if k not in ("scenes", "store")} == \
        {"duration": 0.002, "sampling_rate": 10e3, "retries": 1}
    got = read["scenes"]
    assert len(got) == 3 + 4
    assert got[0] == scenes.shear_cell(size=(8, 8), height=10, pressure=500.0,
                                       material=Material(0.005, 1050.0, kn=3e4))
    assert got[1].seed == 7 and got[1].material.friction == 0.3 and got[1].material.kn == 3e4
    assert got[2].kind == "inclined_chute" and got[2].angle == 22.0
    grid = [(c.wall_velocity, c.material.restitution, c.material.kn) for c in got[3:]]
    assert grid == [(1.0, 0.5, 3e4), (1.0, 0.9, 3e4), (2.0, 0.5, 3e4), (2.0, 0.9, 3e4)]
    with open(tmp_path / "sweep_small.toml", "w") as f:  # the example reads
        f.write((Path(__file__).parent.parent / "scenes" / "sweeps" / "sweep_small.toml")
                .read_text().replace("../small_shear_cell.toml", str(
                    Path(__file__).parent.parent / "scenes" / "small_shear_cell.toml")))
    example = sweeps.read_sweep(tmp_path / "sweep_small.toml")
    assert len(example["scenes"]) == 6 and example["duration"] == 0.01


@pytest.mark.parametrize("text, match", [
    ('store = "s"\nduraton = 1.0\nscenes = ["c.toml"]', "unknown key 'duraton'"),
    ('duration = 1.0\nscenes = ["c.toml"]', "missing key 'store'"),
    ('store = "s"\nmax_blocks = 0\nscenes = ["c.toml"]', "max_blocks = 0 must be >= 1"),
    ('store = "s"\nduration = inf\nscenes = ["c.toml"]', "duration = inf must be finite"),
    ('store = "s"\nduration = 1e-6\nsampling_rate = 1e3\nscenes = ["c.toml"]', "no sample"),
    ('store = "s"', "no runs"),
    ('store = "s"\nscenes = [3]', r"scenes\[0\] = 3 must be of type"),
    ('store = "s"\nscenes = ["c.toml", {file = "c.toml", wall_velocty = 2.0}]',
     r"scenes\[1\].*unknown key 'wall_velocty'"),
    ('store = "s"\nscenes = [{file = "c.toml", angle = 20.0}]',
     "key 'angle' does not apply to kind = 'shear_cell'"),
    ('store = "s"\nscenes = [{kind = "shear_cell", run = {duration = 1.0}}]',
     "key 'run' does not apply in a sweep"),
    ('store = "s"\nscenes = ["missing.toml"]', "no such scene file"),
    ('store = "s"\n[grid]\nseed = [0, 1]', "grid: missing key 'base'"),
    ('store = "s"\n[grid]\nbase = "c.toml"\nseed = 3', "grid.seed = 3 must be of type array"),
    ('store = "s"\n[grid]\nbase = "c.toml"\nwall_velocity = [1.0, -1.0]',
     "grid point wall_velocity = -1.0: wall_velocity = -1.0 must be >= 0"),
    ('store = "s"\n[grid]\nbase = "c.toml"\n[grid.material]\nfriction = [-0.1]',
     "material.friction = -0.1 must be >= 0"),
])
def test_bad_sweep_files_name_the_key(tmp_path, text, match):
    (tmp_path / "c.toml").write_text('kind = "shear_cell"\nsize = [8, 8]\nheight = 10\n')
    path = tmp_path / "s.toml"
    path.write_text(text + "\n")
    with pytest.raises((ValueError, OSError), match=match) as info:
        sweeps.read_sweep(path)
    assert str(path) in str(info.value)


def test_command_line_dry_run_and_errors(tmp_path, capsys):
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP_FILE)
    assert main(["sweep", str(path), "--dry-run", "--store", str(tmp_path / "elsewhere")]) == 0
    out = capsys.readouterr().out
    assert "4 runs" in out and "0 finished, 0 partial, 4 pending" in out
    assert sweeps.run_id(_cell(3), **RECORD) in out
    assert str(tmp_path / "elsewhere") in out and not (tmp_path / "elsewhere").exists()
    path.write_text(SWEEP_FILE.replace("max_blocks = 1", "max_blocks = 1\nworkers = 2"))
    with pytest.raises(SystemExit) as info:
        main(["sweep", str(path)])
    assert info.value.code == 2
    assert "unknown key 'workers'" in capsys.readouterr().err


def test_basalseis_regimes_sweep_is_a_plain_module():
    import basalseis.regimes.sweep as module

    assert basalseis.regimes.sweep is module and not callable(module)
    assert module.open_runs is sweeps.open_runs and callable(module.sweep)
