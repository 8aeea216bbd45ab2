"""The body kinematics Method 1 computes for itself on arrays of samples (dynval.methods.bodies.forward),
against Pinocchio's own forwardKinematics called sample by sample here (data.oMi, data.v, data.a), and
its 2T against the CRBA's v^T M v; Method 1's 12 readings against the same readings on 2T written out
here from those Pinocchio calls.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from dynval.methods import bodies
from dynval.references.batched import has_mimic
from dynval.robots import load_robot

#: arms whose joints cover the array families: RZ/RY/RX (ur5, kinova), continuous
#: (RUBZ: kinova; RUBX: the continuous double pendulum); the panda (a mimic finger) takes the loop
ARMS = ("panda", "ur5", "kinova", "double_pendulum_continuous")


def pinocchio_states(model, q, v, a):
    """data.oMi, data.v, data.a of every joint, sample by sample (the independent value)."""
    data = model.createData()
    n, nb = len(q), model.njoints - 1
    out = {k: np.empty((n, nb, 3)) for k in ("position", "linear", "angular", "acc_linear", "acc_angular")}
    out["rotation"] = np.empty((n, nb, 3, 3))
    for i in range(n):
        pin.forwardKinematics(model, data, q[i], v[i], a[i])
        for j in range(1, model.njoints):
            out["rotation"][i, j - 1] = data.oMi[j].rotation
            out["position"][i, j - 1] = data.oMi[j].translation
            out["linear"][i, j - 1] = data.v[j].linear
            out["angular"][i, j - 1] = data.v[j].angular
            out["acc_linear"][i, j - 1] = data.a[j].linear
            out["acc_angular"][i, j - 1] = data.a[j].angular
    return out


def random_states(model, n, seed=3):
    rng = np.random.default_rng(seed)
    pin.seed(seed)
    q = np.array([pin.randomConfiguration(model) for _ in range(n)])
    return q, rng.normal(size=(n, model.nv)), rng.normal(size=(n, model.nv))


@pytest.mark.parametrize("name", ARMS)
def test_forward_on_arrays_is_pinocchio_forward_kinematics(name):
    model = load_robot(name).model
    # the array path, not the loop, except with mimic joints (the Panda's finger), which take the loop
    assert (bodies._families(model) is None) == has_mimic(model)
    q, v, a = random_states(model, 40)
    want = pinocchio_states(model, q, v, a)
    got = bodies.forward(model, q, v, a)
    for field, value in want.items():
        np.testing.assert_allclose(getattr(got, field), value, rtol=0, atol=1e-13, err_msg=f"{name}: {field}")
    without = bodies.forward(model, q, v, world=False)
    if bodies._families(model) is not None:  # the loop has the placements anyway and keeps them
        assert without.rotation is None and without.acc_linear is None
    np.testing.assert_array_equal(without.linear, got.linear)


def test_forward_in_blocks_equals_one_call(monkeypatch):
    model = load_robot("ur5").model
    q, v, a = random_states(model, 23)
    whole = bodies.forward(model, q, v, a)
    monkeypatch.setattr(bodies, "BLOCK", 5)
    parts = bodies.forward(model, q, v, a)
    for field in bodies.Kinematics.__dataclass_fields__:
        np.testing.assert_array_equal(getattr(parts, field), getattr(whole, field))


def test_twice_kinetic_energy_is_crba_quadratic_form():
    model = load_robot("panda").model
    q, v, _ = random_states(model, 15)
    data = model.createData()
    want = []
    for i in range(len(q)):
        m = np.array(pin.crba(model, data, q[i]))
        m = np.triu(m) + np.triu(m, 1).T
        want.append(v[i] @ m @ v[i])
    np.testing.assert_allclose(bodies.twice_kinetic_energy(model, q, v), want, rtol=1e-12)


def test_method1_joint_arm_readings_from_pinocchio_energy():
    """Method 1 on a general arm: J* = JS + (2T - JS w^2) / den^2 per reading, with 2T summed here
    body by body from Pinocchio's data.v (the per-sample loop the array code replaced)."""
    from dynval.methods import METHODS
    from dynval.trajectories import Samples

    robot = load_robot("ur5")
    model = robot.model
    n = 30
    t = np.arange(n) * 0.02
    q0 = np.array([0.1, -0.8, 1.1, -0.4, 0.6, 0.2])
    q = q0 + np.outer(np.sin(2 * t), np.linspace(0.3, 0.8, 6)) + np.outer(t, [0.5, -0.2, 0.1, 0.3, -0.4, 0.2])
    v = np.gradient(q, t, axis=0)
    samples = Samples(name="t", sampling="exact", k=np.arange(n), t=t, q=q, v=v, a=np.gradient(v, t, axis=0),
                      a_defined=np.ones(n, bool))
    states = pinocchio_states(model, q, v, np.zeros_like(v))
    two_t = np.zeros(n)
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        w = states["angular"][:, j - 1]
        vs = states["linear"][:, j - 1] + np.cross(w, inertia.lever)
        two_t += inertia.mass * np.sum(vs**2, axis=1) + np.einsum("ni,ij,nj->n", w, inertia.inertia, w)
    j_own = []
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    for j in range(1, model.njoints):
        s = np.asarray(data.joints[j].S).reshape(6, -1)[3:, 0]
        j_own.append(s @ model.inertias[j].inertia @ s)
    j_own = np.array(j_own)
    spec = METHODS["method1"]
    for variant in ("inst-mean-inst", "med-midrange-inst", "med-mean-mean"):
        out = {s.quantity: s for s in spec.run(robot, samples, variant=variant, settings=None)}
        np.testing.assert_allclose(out["T"].values, 0.5 * two_t, rtol=1e-13)
        den_kind, avg, _ = variant.split("-")
        for i in range(6):
            w = v[:, i]
            if den_kind == "inst":
                want = two_t / w**2
            else:
                den = w.mean() if avg == "mean" else 0.5 * (w.max() + w.min())
                want = j_own[i] + (two_t - j_own[i] * w**2) / den**2
            got = out[f"Jred{i + 1}"]
            np.testing.assert_allclose(got.values[got.defined], want[got.defined], rtol=1e-11)
