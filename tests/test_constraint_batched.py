"""The batched constrained inverse dynamics of the closed-loop 6R2T arm (ClosedLoop.inverse_dynamics_batch and
the ``constraint`` reference built on it).

Independent values: the KKT system written out in this file sample by sample, from Pinocchio's own calls
(``pin.crba``, ``pin.nonLinearEffects``, ``pin.getFrameJacobian`` for the load) and the loop's per-sample
closure Jacobian and drift, solved with ``np.linalg.solve`` one sample at a time and its condition number
taken by ``np.linalg.cond``; the equations of motion and the closure's acceleration constraint the solution
must satisfy; the singular KKT matrix of a dead-point pose (the elbow straight, actuator 4 in line with link 2).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from inputs import random_2r_base

from dynval.closures import DeadPointError
from dynval.loop_dynamics import ClosedLoop
from dynval.paper.case import PAPER
from dynval.robots import with_gravity


@pytest.fixture(scope="module")
def case(sixr2t_robot):
    """(robot, closed random samples, settings with gravity and the load RT at C, loop with that gravity)."""
    from dynval.paper.sixr2t import sixr2t_samples

    robot = sixr2t_robot
    samples = sixr2t_samples(robot, base=random_2r_base(30, seed=11))
    settings = PAPER.settings(cg=1)
    loop = ClosedLoop(with_gravity(robot.model, settings.gravity_vector), robot.closures)
    return robot, samples, settings, loop


def _kkt_by_hand(loop: ClosedLoop, q, v, a_ind, independent, actuated, force=None, frame=None):
    """One sample's KKT system written out here: (kkt, rhs) in the unknowns (qdd, lambda, F)."""
    import pinocchio as pin

    model = loop.model
    data = model.createData()
    nv, nc = model.nv, loop.nc
    ind = [model.joints[model.getJointId(j)].idx_v for j in independent]
    act = [model.joints[model.getJointId(j)].idx_v for j in actuated]
    na = len(act)
    mass = np.array(pin.crba(model, data, q))
    mass = np.triu(mass) + np.triu(mass, 1).T  # symmetric whatever the binding fills in
    h = np.array(pin.nonLinearEffects(model, data, q, v))
    tau = np.zeros(nv)
    if frame is not None:
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jac = pin.getFrameJacobian(model, data, model.getFrameId(frame), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        tau = jac[:3].T @ np.asarray(force, float)
    jc, gamma = loop.jacobian(q), loop.drift(q, v)
    m = nv + nc + na
    kkt = np.zeros((m, m))
    kkt[:nv, :nv] = mass
    kkt[:nv, nv:nv + nc] = -jc.T
    for col, j in enumerate(act):
        kkt[j, nv + nc + col] = -1.0
    kkt[nv:nv + nc, :nv] = jc
    for row, j in enumerate(ind):
        kkt[nv + nc + row, j] = 1.0
    return kkt, np.concatenate([tau - h, -gamma, a_ind]), (mass, h, tau, jc, gamma, act)


def test_the_batch_equals_the_kkt_solved_sample_by_sample(case):
    robot, s, settings, loop = case
    independent = tuple(s.independent)
    iv = [loop.model.joints[loop.model.getJointId(j)].idx_v for j in independent]
    frame, force = settings.load.frame, settings.load_force
    sol = loop.inverse_dynamics_batch(s.q, s.v, s.a[:, iv], independent, load=(frame, force), k=s.k)
    assert sol["F"].shape == (s.n, 2) and sol["lam"].shape == (s.n, loop.nc) and sol["rcond"].shape == (s.n,)
    nv = loop.model.nv
    for i in range(s.n):
        kkt, rhs, (mass, h, tau, jc, gamma, act) = _kkt_by_hand(loop, s.q[i], s.v[i], s.a[i, iv], independent,
                                                                loop.actuated, force, frame)
        x = np.linalg.solve(kkt, rhs)
        scale = np.max(np.abs(x))
        assert scale > 10.0  # real forces (N), not a trivial zero solution
        got = np.concatenate([sol["qdd"][i], sol["lam"][i], sol["F"][i]])
        assert np.max(np.abs(got - x)) <= 1e-12 * scale
        exact = 1.0 / np.linalg.cond(kkt, 2)  # rcond is a lower estimate within a factor of the KKT size
        assert exact / len(kkt) * (1 - 1e-12) <= sol["rcond"][i] <= exact * (1 + 1e-12)
        # the physics the solution must satisfy: M qdd + h = tau_load + S^T F + Jc^T lambda, Jc qdd + gamma = 0,
        # the imposed independent accelerations
        drive = np.zeros(nv)
        drive[act] = sol["F"][i]
        residual = mass @ sol["qdd"][i] + h - tau - drive - jc.T @ sol["lam"][i]
        assert np.max(np.abs(residual)) <= 1e-9 * scale
        assert np.max(np.abs(jc @ sol["qdd"][i] + gamma)) <= 1e-9 * max(1.0, np.max(np.abs(gamma)))
        np.testing.assert_allclose(sol["qdd"][i][iv], s.a[i, iv], rtol=0, atol=1e-12 * np.max(np.abs(s.a[i])))
    # the single-sample call gives the batch's rows
    for i in (0, s.n // 2, s.n - 1):
        one = loop.inverse_dynamics(s.q[i], s.v[i], s.a[i, iv], independent,
                                    tau_ext=loop.frame_force_torque(s.q[i], frame, force), k=int(s.k[i]))
        for key in ("F", "lam", "qdd"):
            np.testing.assert_allclose(one[key], sol[key][i], rtol=0, atol=1e-12 * np.max(np.abs(sol[key][i])))
        assert float(one["rcond"]) == sol["rcond"][i]


def test_the_reference_skips_undefined_samples_and_keeps_the_defined_ones(case):
    """Rows with a_defined False are zero and never solved (a NaN acceleration there does not matter); the
    defined rows equal the all-defined run's; forces follow actuator_quantities (F3 on joint_L3, F4 on L4)."""
    from dynval.references.constraint import actuator_quantities, inverse_dynamics

    robot, s, settings, loop = case
    full = inverse_dynamics(robot, s, settings=settings)
    undefined = np.zeros(s.n, bool)
    undefined[[0, 7, s.n - 1]] = True
    a = s.a.copy()
    a[undefined] = np.nan
    cut = inverse_dynamics(robot, dataclasses.replace(s, a=a, a_defined=~undefined), settings=settings)
    assert np.array_equal(cut["defined"], ~undefined)
    for key in ("F", "lam", "qdd", "rcond"):
        assert np.all(cut[key][undefined] == 0)
        scale = np.max(np.abs(full[key]))
        assert np.max(np.abs(cut[key][~undefined] - full[key][~undefined])) <= 1e-12 * scale
    # the order of F: actuator_quantities' (F3, F4) against the loop's actuated joints (joint_L4, joint_L3)
    independent = tuple(s.independent)
    iv = [loop.model.joints[loop.model.getJointId(j)].idx_v for j in independent]
    i = 3
    kkt, rhs, _ = _kkt_by_hand(loop, s.q[i], s.v[i], s.a[i, iv], independent, loop.actuated, settings.load_force,
                               settings.load.frame)
    x = np.linalg.solve(kkt, rhs)[-2:]  # in loop.actuated's order
    names = [q for q, _, _ in actuator_quantities(robot, loop.actuated)]
    assert names == ["F3", "F4"] and loop.actuated == ("joint_L4", "joint_L3")
    np.testing.assert_allclose(full["F"][i], [x[1], x[0]], rtol=1e-12)


def _dead_pose(robot, loop):
    """The elbow straight (joint_B = 0): actuator 4 (E -> F) lines up with link 2, a dead point."""
    from dynval.paper.sixr2t import INDEPENDENT

    m = robot.model
    q = np.array(m.lowerPositionLimit + m.upperPositionLimit) / 2
    q[m.joints[m.getJointId("joint_A")].idx_q] = 0.5
    q[m.joints[m.getJointId("joint_B")].idx_q] = 0.0
    return loop.solve_positions(q, INDEPENDENT)


def test_a_dead_point_names_the_first_singular_sample(case):
    robot, s, settings, loop = case
    independent = tuple(s.independent)
    iv = [loop.model.joints[loop.model.getJointId(j)].idx_v for j in independent]
    dead = _dead_pose(robot, loop)
    zero = np.zeros(loop.model.nv)
    kkt, _, _ = _kkt_by_hand(loop, dead, zero, np.zeros(2), independent, loop.actuated)
    sv = np.linalg.svd(kkt, compute_uv=False)
    assert sv[-1] / sv[0] < 1e-12  # singular by this file's own KKT matrix
    rows = [4, 9, 15]  # dead-point states at these rows
    q, v, a = s.q.copy(), s.v.copy(), s.a.copy()
    q[rows], v[rows], a[rows] = dead, 0.0, 0.0
    for i in range(s.n):  # every other row is regular by the same measure
        if i not in rows:
            kkt_i, _, _ = _kkt_by_hand(loop, q[i], v[i], a[i, iv], independent, loop.actuated)
            assert np.linalg.cond(kkt_i, 2) < 1e9  # regular (a poorly scaled KKT: masses ~1e3 kg beside ones)
    k = 100 + 2 * np.arange(s.n)  # sample indices that are not the row numbers
    with pytest.raises(DeadPointError, match=r"^dead point at k = 108: the constrained inverse dynamics is singular "
                                             r"\(reciprocal condition [0-9.e+-]+\); the actuators joint_L4, joint_L3 "
                                             r"cannot drive joint_A, joint_B there$") as info:
        loop.inverse_dynamics_batch(q, v, a[:, iv], independent, load=(settings.load.frame, settings.load_force), k=k)
    assert info.value.k == 108 and 0 <= info.value.rcond < 1e-12
    # the reference: the dead rows are undefined, with their k named; the other rows are the regular solve's
    from dynval.references import constraint
    from dynval.references.constraint import inverse_dynamics

    samples = dataclasses.replace(s, k=k, q=q, v=v, a=a)
    out = inverse_dynamics(robot, samples, settings=settings)
    regular = inverse_dynamics(robot, dataclasses.replace(s, k=k), settings=settings)
    dead_rows = np.zeros(s.n, bool)
    dead_rows[rows] = True
    assert np.array_equal(out["defined"], ~dead_rows & s.a_defined)
    assert "dead point" in out["why"] and "(k = 108, 118, 130)" in out["why"]
    np.testing.assert_array_equal(out["F"][~dead_rows], regular["F"][~dead_rows])
    assert np.all(out["F"][dead_rows] == 0.0)
    defined = np.ones(s.n, bool)
    defined[4] = False
    out = inverse_dynamics(robot, dataclasses.replace(samples, a_defined=defined), settings=settings)
    assert "(k = 118, 130)" in out["why"]  # an undefined row is not solved, so not named
    series = constraint.run(robot, samples, settings=dataclasses.replace(settings, quantities=frozenset({"F"})))
    assert all(not x.defined[4] and "k = 108, 118, 130" in x.why_undefined for x in series)
    # one sample without k: the message names none
    with pytest.raises(DeadPointError, match=r"^dead point: the constrained"):
        loop.inverse_dynamics(dead, zero, np.zeros(2), independent)


def test_regularity_from_the_estimate_gives_the_svd_verdicts():
    """Matrices U diag(s) V^T with reciprocal 2-norm conditions spread around the threshold (1e-14..1e-10,
    a dense grid near 1e-12): regular_stack's verdicts are the SVD's, its rcond a lower estimate within the
    matrix size; a non-finite and an exactly singular matrix are not regular."""
    from dynval.closures import SINGULAR_RCOND, regular_stack

    rng = np.random.default_rng(5)
    m = 10
    wanted = np.concatenate([np.logspace(-14, -10, 40), SINGULAR_RCOND * np.linspace(0.5, 2.0, 31), [1.0, 0.3]])
    stack = []
    for r in wanted:
        u, _ = np.linalg.qr(rng.normal(size=(m, m)))
        w, _ = np.linalg.qr(rng.normal(size=(m, m)))
        stack.append(u @ np.diag(np.logspace(0, np.log10(r), m)) @ w.T * rng.uniform(0.1, 10))
    stack = np.array(stack)
    rcond, regular = regular_stack(stack)
    svd = np.linalg.svd(stack, compute_uv=False)
    exact = svd[:, -1] / svd[:, 0]
    np.testing.assert_array_equal(regular, exact >= SINGULAR_RCOND)
    assert np.all(rcond <= exact * (1 + 1e-9)) and np.all(rcond >= exact / m * (1 - 1e-9))
    bad = np.array([np.eye(3), np.full((3, 3), np.nan), np.ones((3, 3))])
    rcond, regular = regular_stack(bad)
    assert regular.tolist() == [True, False, False] and rcond[1] == 0.0 and rcond[2] < 1e-15
