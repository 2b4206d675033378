"""The model/data split (Pinocchio's Model and Data): a built model is immutable and shared, what an evaluation
writes is the caller's (a ``Workspace``), and loads (payload, point wrenches) are arguments of the calls."""

import hashlib
import threading

import numpy as np
import pytest

from wrist_model import RodModel, WristModel, compiled
from wrist_model.integrators import ImplicitIntegrator
from wrist_model.loads import PointWrench

PATHS = [pytest.param(True, id="numba"), pytest.param(False, id="numpy")]


def _path(use_compiled: bool) -> None:
    if use_compiled and not compiled.AVAILABLE:
        pytest.skip("numba is not installed")


def _state(model) -> dict:
    """Every array the model holds (its own and its kernels'), its bodies and payload, by content."""

    def digest(value) -> str:
        if isinstance(value, np.ndarray):
            return hashlib.sha256(value.tobytes() + str(value.shape).encode()).hexdigest()
        if isinstance(value, tuple | list):
            return "(" + ",".join(digest(v) for v in value) + ")"
        return repr(value)

    out = {
        name: digest(value) for name, value in vars(model).items() if isinstance(value, np.ndarray | tuple)
    }
    out["bodies"] = repr([(b.name, b.s, b.mass) for b in model.bodies])
    out["payload_mass"] = repr(model.payload_mass)
    for name in ("grid", "tendon_set"):
        out[name] = digest(tuple(v for v in vars(getattr(model, name)).values() if isinstance(v, np.ndarray)))
    return out


def _calls(model: WristModel, payload: float | None, tensions: np.ndarray) -> dict[str, np.ndarray]:
    """What a caller of the shared model computes with ``payload`` kg in the hand."""
    q = model.statics(tensions, payload_mass=payload)
    qd = np.linspace(-0.5, 0.5, model.n_dof)
    integrator = ImplicitIntegrator(model.carrying(payload), dt=0.005)
    _, qs, _ = integrator.run(q, np.zeros(model.n_dof), 0.05, tensions)
    return {
        "statics": q,
        "dynamics M": model.dynamics(q, qd, tensions, payload_mass=payload).M,
        "inverse dynamics": model.inverse_dynamics(q, qd, qd, tensions, payload_mass=payload),
        "energy": np.array(model.energy(q, qd, payload_mass=payload)),
        "integrator": qs[-1],
    }


@pytest.mark.parametrize("use_compiled", PATHS)
def test_statics_with_a_payload_leaves_the_model_unchanged(use_compiled):
    _path(use_compiled)
    wrist = WristModel.from_yaml()
    wrist.use_compiled = use_compiled
    tensions = wrist.motor_tensions([2.0, 12.0, 2.0, 12.0], 2.0)
    bare = wrist.statics(tensions)
    before, arrays = _state(wrist), wrist.kernel_arrays
    loaded = wrist.statics(tensions, payload_mass=0.5)
    wrist.dynamics(loaded, loaded, tensions, payload_mass=0.8)
    assert _state(wrist) == before and wrist.kernel_arrays is arrays
    assert wrist.payload_mass == 0.0
    np.testing.assert_array_equal(wrist.statics(tensions), bare)
    # the payload did act, and as a wrist that carries it: the same answer to the bit
    assert wrist.angles(loaded)[0] > wrist.angles(bare)[0] + np.radians(1.0)
    np.testing.assert_array_equal(loaded, wrist.with_payload(0.5).statics(tensions))


@pytest.mark.parametrize("use_compiled", PATHS)
def test_two_threads_sharing_one_model_get_what_each_gets_alone(use_compiled):
    """Two callers of one model at once, one with no payload and one with 0.8 kg (statics, dynamics, inverse
    dynamics, energy and an integrator each): each gets, to the bit, what it gets alone."""
    _path(use_compiled)
    wrist = WristModel.from_yaml()
    wrist.use_compiled = use_compiled
    plans = {
        "bare": (None, wrist.motor_tensions([2.0, 12.0, 2.0, 12.0], 2.0)),
        "loaded": (0.8, wrist.motor_tensions([12.0, 3.0, 12.0, 3.0], 2.0)),
    }
    alone = {name: _calls(wrist, payload, tensions) for name, (payload, tensions) in plans.items()}
    start = threading.Barrier(len(plans))
    together: dict[str, list] = {name: [] for name in plans}

    def caller(name: str) -> None:
        payload, tensions = plans[name]
        start.wait()
        for _ in range(8):
            together[name].append(_calls(wrist, payload, tensions))

    threads = [threading.Thread(target=caller, args=(name,)) for name in plans]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=120.0)
        assert not thread.is_alive()
    for name, runs in together.items():
        assert len(runs) == 8
        for run in runs:
            for key, value in run.items():
                np.testing.assert_array_equal(value, alone[name][key], err_msg=f"{name}: {key}")
    assert wrist.payload_mass == 0.0


def test_integrators_sharing_a_rod_with_point_wrenches_each_keep_their_workspace():
    """The compiled inverse dynamics leaves g and J in the workspace, and the point wrenches are added from
    there: with the workspace on the model, a second caller's kernel could overwrite it in between."""
    rod = _rod()
    rod.add_point_wrench(1.0, force=(0.3, 0.0, 0.0), moment=(0.0, 0.01, 0.0))
    rod.add_point_wrench(0.5, force=(0.0, 0.2, 0.0), follower=True)
    tensions = {"a": np.array([2.0, 0.0]), "b": np.array([0.0, 3.0])}

    def run(name: str) -> np.ndarray:
        integrator = ImplicitIntegrator(rod, dt=0.005, tol=1e-10)
        return integrator.run(np.zeros(rod.n_dof), np.zeros(rod.n_dof), 0.3, tensions[name])[1]

    alone = {name: run(name) for name in tensions}
    results: dict[str, list] = {name: [] for name in tensions}
    start = threading.Barrier(2)

    def caller(name: str) -> None:
        start.wait()
        for _ in range(4):
            results[name].append(run(name))

    threads = [threading.Thread(target=caller, args=(name,)) for name in tensions]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=120.0)
    for name, runs in results.items():
        assert len(runs) == 4
        for trajectory in runs:
            np.testing.assert_array_equal(trajectory, alone[name], err_msg=name)


def _rod() -> RodModel:
    rod = RodModel(
        length=0.2, EI=0.05, GJ=0.04, EA=50.0, GA=40.0, rho_A=0.2, rho_J=4e-6, strains=("kx", "ky"), order=1
    )
    rod.add_tendon((0.01, 0.0))
    rod.add_tendon((0.0, 0.01))
    rod.add_body(1.0, 0.05, (1e-5, 1e-5, 2e-5), (0.0, 0.0, 0.01))
    return rod


def test_a_built_model_refuses_changes_and_its_arrays_are_read_only():
    rod = _rod()
    rod.statics([1.0, 1.0])
    with pytest.raises(RuntimeError, match=r"add_body: this rod model is built .* immutable"):
        rod.add_body(0.5, 0.1, (1e-5, 1e-5, 1e-5))
    with pytest.raises(RuntimeError, match="add_point_wrench"):
        rod.add_point_wrench(1.0, force=(1.0, 0.0, 0.0))
    dyn = rod.dynamics(np.zeros(rod.n_dof), tensions=[1.0, 1.0])
    for array in (dyn.K, rod.D, rod.node_inertia, rod.grid.Phi, rod.tendon_set.A_Phi):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0
    assert isinstance(rod.tendons, tuple) and isinstance(rod.bodies, tuple)


@pytest.mark.parametrize("use_compiled", PATHS)
def test_a_point_wrench_of_a_call_acts_as_one_of_the_model(use_compiled):
    """``wrenches=`` of a call gives, to the bit, what the same wrench added to the model gives."""
    _path(use_compiled)
    force, moment = (0.4, -0.1, 0.2), (0.0, 0.02, 0.0)
    constant, plain = _rod(), _rod()
    constant.add_point_wrench(1.0, force=force, moment=moment)
    call = (PointWrench(1.0, np.array(force), np.array(moment)),)
    for rod in (constant, plain):
        rod.use_compiled = use_compiled
    tensions = np.array([1.0, 2.0])
    q = constant.statics(tensions)
    np.testing.assert_array_equal(plain.statics(tensions, wrenches=call), q)
    qd = np.linspace(-1.0, 1.0, constant.n_dof)
    np.testing.assert_array_equal(
        plain.dynamics(q, qd, tensions, call).F, constant.dynamics(q, qd, tensions).F
    )
    np.testing.assert_array_equal(
        plain.inverse_dynamics(q, qd, qd, tensions, call), constant.inverse_dynamics(q, qd, qd, tensions)
    )
    np.testing.assert_array_equal(
        plain.equilibrium_residual(q, tensions, wrenches=call)[1],
        constant.equilibrium_residual(q, tensions)[1],
    )
    assert plain.energy(q, qd, call) == constant.energy(q, qd)
    assert not np.array_equal(plain.statics(tensions), q)  # without it, another equilibrium


def test_a_point_wrench_off_the_grid_is_refused_naming_the_station_to_add():
    rod = _rod()
    with pytest.raises(ValueError, match=r"s = 0\.37 needs a node of the grid there: add_station\(0\.37\)"):
        rod.statics([1.0, 1.0], wrenches=[PointWrench(0.37, np.zeros(3), np.zeros(3))])
    with pytest.raises(ValueError, match="PointWrench"):
        rod.dynamics(np.zeros(rod.n_dof), tensions=[1.0, 1.0], wrenches=[(1.0, (0.0, 0.0, 1.0))])


@pytest.mark.parametrize("use_compiled", PATHS)
def test_a_workspace_serves_only_a_model_of_its_shape(use_compiled):
    _path(use_compiled)
    rod, other = _rod(), RodModel(length=0.1, EI=0.1, GJ=0.1, EA=10.0, GA=10.0, rho_A=0.1, rho_J=1e-5)
    rod.use_compiled = use_compiled
    zeros = np.zeros(rod.n_dof)
    own = rod.inverse_dynamics(zeros, zeros, zeros, [1.0, 1.0], workspace=rod.workspace())
    np.testing.assert_array_equal(own, rod.inverse_dynamics(zeros, zeros, zeros, [1.0, 1.0]))
    with pytest.raises(ValueError, match=r"workspace of 10 nodes .* model of 8 nodes .* model.workspace"):
        rod.inverse_dynamics(zeros, zeros, zeros, [1.0, 1.0], workspace=other.workspace())


def test_with_payload_is_the_legacy_set_payload_without_changing_the_model():
    wrist = WristModel.from_yaml()
    before = _state(wrist)
    carrying = wrist.with_payload(0.4)
    legacy = WristModel.from_yaml()
    legacy.set_payload(0.4)
    assert _state(wrist) == before
    assert carrying.payload_mass == legacy.payload_mass == 0.4
    assert carrying.with_payload(0.4) is carrying and carrying.carrying(None) is carrying
    assert wrist.with_payload(0.0) is wrist
    tensions = wrist.motor_tensions([2.0, 12.0, 2.0, 12.0], 2.0)
    q = carrying.statics(tensions)
    np.testing.assert_array_equal(q, legacy.statics(tensions))
    np.testing.assert_array_equal(q, wrist.statics(tensions, payload_mass=0.4))
    np.testing.assert_array_equal(carrying.statics(tensions, payload_mass=0.0), wrist.statics(tensions))
    assert carrying.grid is wrist.grid and carrying.K is wrist.K  # shared, not rebuilt
    with pytest.raises(ValueError, match="payload mass must be finite and >= 0 kg"):
        wrist.statics(tensions, payload_mass=-0.1)
