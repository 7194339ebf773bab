"""diffdrive.distributed on a real dask.distributed cluster of 2 worker processes.

The reference is always the local rollout of the same robots (itself tested against
closed forms and SciPy in test_rollout.py): distributed results must equal it bit
for bit, whatever the chunking, and bad input must fail on the client exactly as
locally before the scheduler sees a task.
"""

from __future__ import annotations

import os
import pickle
import re
import signal
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import dask.array as da
import numpy as np
import pytest
from conftest import w2_inputs, w2_model
from dask.distributed import Client, LocalCluster
from distributed.diagnostics.plugin import SchedulerPlugin

import diffdrive as dd
from diffdrive import distributed as ddd

Array = np.ndarray[Any, np.dtype[np.float64]]


@pytest.fixture(scope="module")
def client() -> Iterator[Client]:
    """Two worker processes (not threads), one thread each; always closed."""
    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            scheduler_port=0,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def same_bits(got: Array, want: Array) -> bool:
    """Bit-for-bit equality (distinguishes -0.0 from 0.0, NaN payloads...)."""
    return got.shape == want.shape and got.dtype == want.dtype and got.tobytes() == want.tobytes()


def w1_like(n: int, t: int, seed: int) -> tuple[Array, Array]:
    """Unicycles from scattered poses under smooth per-robot controls."""
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-1.0, 1.0, (n, 3))
    phase = rng.uniform(0.0, 2 * np.pi, (n, 1))
    k = np.arange(t)[None, :]
    u = np.stack([0.5 + 0.2 * np.sin(0.01 * k + phase), 0.8 * np.cos(0.02 * k + phase)], axis=2)
    return x0, np.ascontiguousarray(u)


# --- bit-identical results -------------------------------------------------------


def test_100k_robots_in_uneven_chunks_equal_the_local_rollout(client: Client) -> None:
    n, t, dt = 100_000, 16, 0.01
    x0, u = w1_like(n, t, seed=1)
    # Uneven chunks (9 of them, the last shorter, none a multiple of the SIMD block).
    x0_d = da.from_array(x0, chunks=(11_111, 3))
    u_d = da.from_array(u, chunks=(11_111, t, 2))
    final = ddd.rollout(dd.Unicycle(), x0_d, u_d, dt, final_only=True)
    assert final.numblocks[0] == 10 and final.chunks[0] == x0_d.chunks[0]
    want = dd.rollout(dd.Unicycle(), x0, u, dt, final_only=True)
    assert same_bits(final.compute(), want)
    # Whole trajectories too.
    traj = ddd.rollout(dd.Unicycle(), x0_d, u_d, dt)
    assert traj.shape == (n, t + 1, 3) and traj.chunks[0] == x0_d.chunks[0]
    assert same_bits(traj.compute(), dd.rollout(dd.Unicycle(), x0, u, dt))


@pytest.mark.parametrize("chunks", [3, 7, 64, (100, 1, 2, 97)])
def test_any_chunking_gives_the_same_bits(client: Client, chunks: int | tuple[int, ...]) -> None:
    # The SIMD path (CoupledDrive + RK4, blocks of 8 robots) with per-robot states and
    # controls, in chunks that split its blocks.
    n, t = 200, 50
    x0, u = w2_inputs(n, t)
    model = w2_model()
    got = ddd.rollout(model, x0, u, 0.001, chunks=chunks).compute()
    assert same_bits(got, dd.rollout(model, x0, u, 0.001))


@pytest.mark.parametrize(
    ("model", "method", "x0", "u"),
    [
        # Generic paths: Euler, the exact step, a 1-state model; shared rows broadcast.
        (dd.Unicycle(), "euler", np.array([0.1, 0.2, 0.3]), np.array([[[0.5, 0.1]]])),
        (dd.FirstOrderMotor(k1=120.0, k2=9.0), "exact", np.zeros((1, 1)), None),
        (dd.FirstOrderMotor(k1=120.0, k2=9.0), "rk4", None, np.full((1, 30, 1), 4.0)),
    ],
)
def test_generic_paths_and_broadcast_inputs(
    client: Client, model: Any, method: Any, x0: Array | None, u: Array | None
) -> None:
    n, t = 257, 30
    rng = np.random.default_rng(2)
    x0 = rng.normal(size=(n, model.STATE_SIZE)) if x0 is None else x0
    u = rng.normal(size=(n, t, model.INPUT_SIZE)) if u is None else u
    got = ddd.rollout(model, x0, u, 0.01, method=method, steps=t, chunks=40)
    want = dd.rollout(model, x0, u, 0.01, method=method, steps=t)
    assert got.shape == want.shape and same_bits(got.compute(), want)


def test_per_robot_model_list_equals_local(client: Client) -> None:
    models = [dd.FirstOrderMotor(k1=100.0 + i, k2=5.0 + 0.01 * i) for i in range(300)]
    u = np.linspace(-6, 6, 300 * 40).reshape(300, 40, 1)
    got = ddd.rollout(models, np.zeros(1), u, 0.002, method="exact", chunks=37).compute()
    assert same_bits(got, dd.rollout(models, np.zeros(1), u, 0.002, method="exact"))


@pytest.mark.parametrize("robot_chunks", [1000, 333, 64])
def test_closed_loop_tracking_equals_local_whatever_the_chunks(client: Client, robot_chunks: int) -> None:
    # The reference's phases are spread over the whole batch: each chunk must track the
    # phases of its own robots, not restart at phase 0.
    n, t = 1000, 200
    hand = dd.HandPoint(offset=0.1)
    circle = dd.HandTracker(
        hand=hand,
        gain=2.0,
        reference=dd.CircleReference(center=(0, 0), radius=1.0, angular_rate=0.5, robots=n),
    )
    eight = dd.HandTracker(
        hand=hand,
        gain=(2.0, 3.0),
        reference=dd.FigureEightReference(
            center=(0, 0), half_width=1.0, half_height=0.5, angular_rate=0.4, robots=n
        ),
    )
    x0 = np.random.default_rng(3).uniform(-0.5, 0.5, (n, 3))
    for tracker, method in ((circle, "rk4"), (eight, "euler")):
        got = ddd.rollout_closed_loop(
            dd.Unicycle(), tracker, da.from_array(x0, chunks=(robot_chunks, 3)), t, 0.01, method=method
        )
        assert got.chunks[0] == da.from_array(x0, chunks=(robot_chunks, 3)).chunks[0]
        want = dd.rollout_closed_loop(dd.Unicycle(), tracker, x0, t, 0.01, method=method)
        assert same_bits(got.compute(), want)
    # One shared initial state, the count from `robots`, final states only.
    got = ddd.rollout_closed_loop(
        dd.Unicycle(), circle, np.zeros(3), t, 0.01, robots=n, final_only=True, chunks=robot_chunks
    )
    want = dd.rollout_closed_loop(dd.Unicycle(), circle, np.zeros(3), t, 0.01, robots=n, final_only=True)
    assert same_bits(got.compute(), want)


@pytest.mark.parametrize("cls", [dd.CircleReference, dd.FigureEightReference])
def test_first_robot_shifts_the_phase_index_and_round_trips(cls: Any) -> None:
    # What a chunk's reference relies on: robot n of the slice is robot first + n.
    extra = {"radius": 1.0} if cls is dd.CircleReference else {"half_width": 1.0, "half_height": 0.5}
    whole = cls(center=(0.5, -1.0), angular_rate=0.7, robots=96, **extra)
    part = cls(center=(0.5, -1.0), angular_rate=0.7, robots=96, first_robot=37, **extra)
    assert (whole.first_robot, part.first_robot) == (0, 37)
    assert [part.phase(n) for n in range(10)] == [whole.phase(37 + n) for n in range(10)]
    assert part.reference(3, 1.25) == whole.reference(40, 1.25)
    assert pickle.loads(pickle.dumps(part)) == part and part != whole
    assert "first_robot=37" in repr(part) and "first_robot" not in repr(whole)
    with pytest.raises(dd.ParameterError, match="first_robot"):
        cls(center=(0, 0), angular_rate=0.7, robots=96, first_robot=-1, **extra)


# --- per-robot parameters and sweeps ----------------------------------------------


def test_per_robot_parameters_from_dask_arrays_equal_the_local_models(client: Client) -> None:
    n, t = 2000, 60
    rng = np.random.default_rng(4)
    k1 = rng.uniform(50.0, 200.0, n)
    k2 = rng.uniform(2.0, 20.0, n)
    u = rng.uniform(-6.0, 6.0, (1, t, 1))
    per_robot = ddd.PerRobot(
        dd.FirstOrderMotor, k1=da.from_array(k1, chunks=250), k2=da.from_array(k2, chunks=250)
    )
    got = ddd.rollout(per_robot, np.zeros(1), u, 0.005, method="exact")
    assert got.chunks[0] == (250,) * 8
    local_models = [dd.FirstOrderMotor(k1=a, k2=b) for a, b in zip(k1, k2)]
    want = dd.rollout(local_models, np.zeros(1), u, 0.005, method="exact")
    assert same_bits(got.compute(), want)
    # NumPy parameters, a lambda factory (shipped by cloudpickle), a vector parameter.
    geometry = np.column_stack([np.full(n, 0.05), rng.uniform(0.1, 0.3, n)])
    per_robot = ddd.PerRobot(
        lambda wheel: dd.HandPointUnicycle(hand=dd.HandPoint(offset=wheel[1])), wheel=geometry
    )
    x0, uu = w1_like(n, 20, seed=5)
    got = ddd.rollout(per_robot, x0, uu, 0.01, chunks=300)
    want = dd.rollout(per_robot.models(), x0, uu, 0.01)
    assert same_bits(got.compute(), want)


def test_grid_sweep_is_labelled_and_equals_the_local_rollout(client: Client) -> None:
    k1 = np.array([80.0, 120.0, 160.0])
    k2 = np.array([4.0, 8.0, 12.0, 16.0])
    initial = np.array([[0.0], [5.0], [-5.0], [20.0], [1.0]])
    u = np.full((1, 100, 1), 3.0)
    result = ddd.sweep(dd.FirstOrderMotor, ddd.grid(k1=k1, k2=k2), initial, u, 0.01, method="exact", chunks=10)
    assert result.states.shape == (3, 4, 5, 1)
    assert result.dims == ("k1", "k2", "initial_condition", "state")
    assert result.parameters.axes is not None and list(result.parameters.axes) == ["k1", "k2"]
    got = result.states.compute()
    models = [dd.FirstOrderMotor(k1=a, k2=b) for a in k1 for b in k2 for _ in initial]
    want = dd.rollout(models, np.tile(initial, (12, 1)), u, 0.01, method="exact", final_only=True)
    assert same_bits(got, want.reshape(3, 4, 5, 1))
    # The labels point at the right sets: the exact step's closed form for k1[2], k2[1].
    a, b, w0 = k1[2], k2[1], initial[3, 0]
    steady = a * 3.0 / b
    np.testing.assert_allclose(got[2, 1, 3, 0], steady + (w0 - steady) * np.exp(-b * 1.0), rtol=1e-12)


def test_sampled_sweep_with_trajectories_equals_local(client: Client) -> None:
    rng = np.random.default_rng(6)
    samples = ddd.sample(k1=rng.uniform(50, 150, 7), k2=rng.uniform(3, 9, 7))
    initial = rng.normal(size=(4, 1))
    u = rng.normal(size=(4, 25, 1))  # one control sequence per initial condition
    result = ddd.sweep(
        lambda k1, k2: dd.FirstOrderMotor(k1=k1, k2=k2), samples, initial, u, 0.01, final_only=False
    )
    assert result.states.shape == (7, 4, 26, 1) and result.dims[0] == "sample"
    models = [
        dd.FirstOrderMotor(k1=a, k2=b) for a, b in zip(samples.values["k1"], samples.values["k2"]) for _ in range(4)
    ]
    want = dd.rollout(models, np.tile(initial, (7, 1)), np.tile(u, (7, 1, 1)), 0.01)
    assert same_bits(result.states.compute(), want.reshape(7, 4, 26, 1))


def test_percentiles_are_exact_and_means_match(client: Client) -> None:
    x0, u = w1_like(5000, 50, seed=7)
    final = ddd.rollout(dd.Unicycle(), x0, u, 0.01, final_only=True, chunks=512)
    local = dd.rollout(dd.Unicycle(), x0, u, 0.01, final_only=True)
    q = [5.0, 50.0, 95.0]
    assert same_bits(ddd.percentile(final, q).compute(), np.percentile(local, q, axis=0))
    traj = ddd.rollout(dd.Unicycle(), x0, u, 0.01, chunks=512)
    per_step = ddd.percentile(traj, q).compute()
    assert same_bits(per_step, np.percentile(dd.rollout(dd.Unicycle(), x0, u, 0.01), q, axis=0))
    # Dask's own mean adds chunk by chunk: equal to rounding.
    np.testing.assert_allclose(final.mean(axis=0).compute(), local.mean(axis=0), rtol=1e-13, atol=1e-15)


# --- a lost worker ------------------------------------------------------------------


def test_a_worker_killed_mid_computation_does_not_change_the_result(client: Client) -> None:
    n, t = 32_000, 4_000
    x0, _ = w1_like(n, 1, seed=8)
    u = np.broadcast_to([0.5, 0.3], (1, t, 2))
    final = ddd.rollout(dd.Unicycle(), x0, u, 0.01, final_only=True, chunks=2000)  # 16 tasks
    want = dd.rollout(dd.Unicycle(), x0, u, 0.01, final_only=True)
    pids_before = client.run(os.getpid)
    future = client.compute(final)
    deadline = time.monotonic() + 30
    victim = None
    while victim is None and time.monotonic() < deadline:
        busy = [w for w, tasks in client.processing().items() if tasks]
        victim = busy[0] if busy else None
        time.sleep(0.005)
    assert victim is not None, "no task started within 30 s"
    os.kill(pids_before[victim], signal.SIGKILL)
    assert not future.done(), "the computation ended before the worker was killed"
    got = future.result(timeout=300)
    assert same_bits(np.asarray(got), want)
    # The worker really died (its nanny started a new process).
    client.wait_for_workers(2, timeout=60)
    assert pids_before[victim] not in client.run(os.getpid).values()


# --- bad input: the local error, on the client, before any task ----------------------


class GraphCounter(SchedulerPlugin):
    """Counts the graphs (and their tasks) that clients send to the scheduler."""

    def __init__(self) -> None:
        self.graphs = 0
        self.tasks = 0

    def update_graph(self, scheduler: Any, *, keys: Any, tasks: Any = (), **kwargs: Any) -> None:
        self.graphs += 1
        self.tasks += len(tasks)


@pytest.fixture
def graphs(client: Client) -> Iterator[GraphCounter]:
    """The scheduler (in this process, LocalCluster's) counting submitted graphs."""
    counter = GraphCounter()
    scheduler = client.cluster.scheduler
    scheduler.add_plugin(counter, name="graph-counter")
    try:
        yield counter
    finally:
        scheduler.remove_plugin(name="graph-counter")


def test_the_graph_counter_sees_a_submission(client: Client, graphs: GraphCounter) -> None:
    # The check the bad-input tests rely on can fail: a computed rollout is counted.
    ddd.rollout(dd.Unicycle(), np.zeros((4, 3)), np.zeros((1, 2, 2)), 0.01, chunks=2).compute()
    assert graphs.graphs == 1 and graphs.tasks >= 2


def dask_or_numpy(value: Any, as_dask: bool) -> Any:
    if as_dask and isinstance(value, np.ndarray) and value.ndim >= 1 and value.dtype.kind != "O":
        return da.from_array(value, chunks=max(1, value.shape[0] // 3))
    return value


N_BAD = 12
X0 = np.zeros((N_BAD, 3))
U = np.zeros((N_BAD, 5, 2))
MOTOR = dd.FirstOrderMotor(k1=100.0, k2=10.0)

# (name, local call, distributed call) for one fault each; the calls take `as_dask`.
OPEN_LOOP_FAULTS: list[tuple[str, dict[str, Any]]] = [
    ("initial_state last axis", dict(initial_state=np.zeros((N_BAD, 4)))),
    ("initial_state 3-D", dict(initial_state=np.zeros((N_BAD, 1, 3)))),
    ("initial_state ragged list", dict(initial_state=[[0.0, 0.0, 0.0], [0.0]])),
    ("initial_state strings", dict(initial_state=np.full((N_BAD, 3), "a"))),
    ("initial_state complex", dict(initial_state=np.zeros((N_BAD, 3), dtype=complex))),
    ("control input axis", dict(control=np.zeros((N_BAD, 5, 3)))),
    ("control 2-D", dict(control=np.zeros((N_BAD, 2)))),
    ("control strings", dict(control=np.full((N_BAD, 5, 2), "x"))),
    ("steps mismatch", dict(steps=7)),
    ("negative steps", dict(steps=-1)),
    ("robots disagree", dict(control=np.zeros((N_BAD + 1, 5, 2)))),
    ("models disagree", dict(model=[dd.Unicycle()] * 5)),
    ("empty model list", dict(model=[])),
    ("mixed model list", dict(model=[dd.Unicycle()] * 6 + [w2_model()] * 6)),
    ("not a model", dict(model=42)),
    ("negative dt", dict(dt=-0.01)),
    ("NaN dt", dict(dt=float("nan"))),
    ("string dt", dict(dt="0.01")),
    ("unknown method", dict(method="midpoint")),
    ("no exact step", dict(model=w2_model(), initial_state=np.zeros((N_BAD, 5)), method="exact")),
    (
        "unstable step for one per-robot model",
        dict(
            model=[MOTOR] * 7 + [dd.FirstOrderMotor(k1=100.0, k2=1e6)] + [MOTOR] * 4,
            initial_state=np.zeros((N_BAD, 1)),
            control=np.zeros((1, 5, 1)),
        ),
    ),
]


def _capture(call: Callable[[], Any]) -> BaseException:
    with pytest.raises(Exception) as caught:
        call()
    return caught.value


@pytest.mark.parametrize("as_dask", [True, False], ids=["dask", "numpy"])
@pytest.mark.parametrize(("fault", "changes"), OPEN_LOOP_FAULTS, ids=[f for f, _ in OPEN_LOOP_FAULTS])
def test_bad_open_loop_input_fails_on_the_client_as_locally(
    graphs: GraphCounter, fault: str, changes: dict[str, Any], as_dask: bool
) -> None:
    args: dict[str, Any] = dict(model=dd.Unicycle(), initial_state=X0, control=U, dt=0.01) | changes
    local = _capture(lambda: dd.rollout(**args))
    dist_args = {k: dask_or_numpy(v, as_dask) for k, v in args.items()}
    remote = _capture(lambda: ddd.rollout(**dist_args))
    assert (type(remote), str(remote)) == (type(local), str(local))
    assert graphs.graphs == 0


def test_bad_per_robot_parameters_fail_on_the_client_as_locally(graphs: GraphCounter) -> None:
    k2 = np.full(20, 5.0)
    k2[13] = -1.0
    per_robot = ddd.PerRobot(dd.FirstOrderMotor, k1=np.full(20, 100.0), k2=k2)
    local = _capture(lambda: [dd.FirstOrderMotor(k1=100.0, k2=b) for b in k2])
    remote = _capture(lambda: ddd.rollout(per_robot, np.zeros(1), np.zeros((1, 5, 1)), 0.01))
    assert (type(remote), str(remote)) == (type(local), str(local))
    remote = _capture(
        lambda: ddd.sweep(dd.FirstOrderMotor, ddd.grid(k1=[100.0], k2=k2), np.zeros(1), np.zeros((1, 5, 1)), 0.01)
    )
    assert (type(remote), str(remote)) == (type(local), str(local))
    assert graphs.graphs == 0


CLOSED_LOOP_FAULTS: list[tuple[str, dict[str, Any]]] = [
    ("initial_state last axis", dict(initial_state=np.zeros((N_BAD, 2)))),
    ("robots disagree", dict(robots=N_BAD + 1)),
    ("negative robots", dict(robots=-3)),
    ("string robots", dict(robots="12")),
    ("not a controller", dict(controller=dd.Unicycle())),
    ("model for another controller", dict(model=MOTOR)),
    ("string steps", dict(steps="5")),
    ("zero dt", dict(dt=0.0)),
    ("unknown method", dict(method="rk45")),
]


@pytest.mark.parametrize("as_dask", [True, False], ids=["dask", "numpy"])
@pytest.mark.parametrize(("fault", "changes"), CLOSED_LOOP_FAULTS, ids=[f for f, _ in CLOSED_LOOP_FAULTS])
def test_bad_closed_loop_input_fails_on_the_client_as_locally(
    graphs: GraphCounter, fault: str, changes: dict[str, Any], as_dask: bool
) -> None:
    tracker = dd.HandTracker(
        hand=dd.HandPoint(offset=0.1),
        gain=2.0,
        reference=dd.CircleReference(center=(0, 0), radius=1.0, angular_rate=0.5, robots=N_BAD),
    )
    args: dict[str, Any] = dict(
        model=dd.Unicycle(), controller=tracker, initial_state=X0, steps=5, dt=0.01
    ) | changes
    local = _capture(lambda: dd.rollout_closed_loop(**args))
    dist_args = {k: dask_or_numpy(v, as_dask) for k, v in args.items()}
    remote = _capture(lambda: ddd.rollout_closed_loop(**dist_args))
    assert (type(remote), str(remote)) == (type(local), str(local))
    assert graphs.graphs == 0


def test_value_errors_inside_dask_arrays_surface_with_global_robot_indices(client: Client) -> None:
    # Non-finite states can only be found by computing: the task's error carries the
    # batch's robot index, not the chunk's.
    x0 = np.zeros((40, 3))
    x0[29, 2] = np.inf
    u = np.full((1, 5, 2), 0.1)
    local = _capture(lambda: dd.rollout(dd.Unicycle(), x0, u, 0.01, check_finite=True))
    lazy = ddd.rollout(dd.Unicycle(), da.from_array(x0, chunks=(8, 3)), u, 0.01, check_finite=True)
    remote = _capture(lazy.compute)
    assert (type(remote), str(remote)) == (type(local), str(local))
    assert "robot 29" in str(local)


@pytest.mark.parametrize("per_robot", [True, False], ids=["per-robot control", "shared control"])
def test_an_inadmissible_control_value_surfaces_as_locally(client: Client, per_robot: bool) -> None:
    # A duty cycle beyond 100 % is found as the rollout reads the controls: in a task,
    # whose message must name the row as the local rollout does.
    motor = dd.PwmMotor(motor=dd.DcMotor.illustrative_soccer(), supply_voltage=6.0)
    u = np.full((40 if per_robot else 1, 6, 1), 50.0)
    u[-1, 4, 0] = 150.0
    x0 = np.zeros((40, 1))
    local = _capture(lambda: dd.rollout(motor, x0, u, 0.001))
    lazy = ddd.rollout(motor, x0, u, 0.001, chunks=9)
    remote = _capture(lazy.compute)
    assert (type(remote), str(remote)) == (type(local), str(local))
    assert ("row [39, 4]" if per_robot else "row [0, 4]") in str(local)


# --- the user page's example runs as written -----------------------------------------


def test_the_docs_local_cluster_example_runs_and_is_right() -> None:
    page = Path(__file__).resolve().parents[3] / "docs" / "distributed.md"
    blocks = re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), re.S)
    assert len(blocks) == 1, "expected one Python block in docs/distributed.md"
    namespace: dict[str, Any] = {"__name__": "__main__"}
    exec(compile(blocks[0], str(page), "exec"), namespace)
    assert namespace["final"].numblocks[0] == 8
    assert np.all(np.isfinite(namespace["mean"]))
    assert namespace["p5"].shape == (3,) and np.all(namespace["p5"] <= namespace["p95"])
    # The sweep's labels against the first-order motor's closed form after 5 s at 3 V.
    speeds = namespace["speeds"]
    axes = namespace["result"].parameters.axes
    k1, k2 = np.meshgrid(axes["k1"], axes["k2"], indexing="ij")
    steady = k1 * 3.0 / k2
    for m, w0 in enumerate([0.0, 10.0, -10.0]):
        want = steady + (w0 - steady) * np.exp(-k2 * 5.0)
        np.testing.assert_allclose(speeds[:, :, m, 0], want, rtol=1e-11)
