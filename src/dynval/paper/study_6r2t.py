"""The paper's 6R2T study as a preset (``dynval paper --robot 6r2t``): robot, path, methods, references, words.

The study is the general machinery's (:func:`dynval.validate.validate`) on the 6R2T arm along the
paper's path, with Method 1 on four elements (``method1-4``) and on six bodies (``method1-6``)
against the exact reduced inertias (``crba``: 2T/omega_i^2 with T the closed loop's kinetic energy,
since the samples' velocities meet the closures), Method 1's premise (constant kinetic energy, solved
exactly on the 6R2T arm), the constrained dynamics (``constraint``: actuator forces, forward
replay) and its second derivation (``lagrange``: the tree's Lagrangian with the closures as
multipliers, compared with ``constraint`` and ``crba`` row by row). The report's 6R2T-specific sentences are generated here from the numbers (``meta``:
``findings``, one short line each, for the summary; ``conventions``, the long explanations, for the page;
``sixr2t`` for metrics.json).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Sequence

import numpy as np

from ..errors import SettingsError
from ..metrics import Series
from ..references.constraint import replay_for
from ..robots import load_robot
from ..study import ReportMeta, Study, StudyRequest, run_study
from .case import PAPER, PaperCase
from .sixr2t import SixR2T

METHODS = ("method1-4", "method1-6")
REFERENCES = ("constraint", "crba", "premise", "lagrange")
#: The variant whose DEN reading gives J* = 2T/omega^2 exactly: the four- vs six-body difference is then
#: the energy model's alone. And the Appendix reading.
EXACT_READING = "inst-midrange-inst"
APPENDIX_READING = "med-midrange-inst"


def _series(study: Study, quantity: str, source: str, variant: str, sampling: str) -> Series | None:
    for s in study.series:
        if (s.quantity, s.source, s.variant, s.sampling) == (quantity, source, variant, sampling):
            return s
    return None


def _fmt(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}"


def _newton(x: float) -> str:
    """A force (N) for people: whole newtons from 100 N up, else 4 significant digits."""
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.4g}"


def _geometry(model) -> tuple[np.ndarray, float, float, float]:
    """The reconstructed geometry read from the model: G (x, y) on the ground, AD, AE, BF (m)."""
    def point(kind: str, name: str) -> np.ndarray:
        if kind == "joint":
            return np.asarray(model.jointPlacements[model.getJointId(name)].translation)[:2]
        return np.asarray(model.frames[model.getFrameId(name)].placement.translation)[:2]

    g = point("joint", "joint_G")
    return g, float(point("frame", "D")[0]), float(point("joint", "joint_E")[0]), float(point("frame", "F")[0])


def summary_findings(study: Study, numbers: dict[str, Any], case: PaperCase = PAPER) -> list[str]:
    """The 6R2T report's key findings for its summary (``meta.findings``): one short sentence each, with
    its numbers, from the same numbers as :func:`findings` (whose long sentences stay in the Conventions)."""
    g, ad, ae, bf = _geometry(study.robot.model)
    out = [f"Geometry reconstructed, not read from the paper (Figure 15 is not in its text; docs/paper-6r2t.md): "
           f"G = ({_fmt(g[0])}, {_fmt(g[1])}) m, AD = {_fmt(ad)} m, AE = {_fmt(ae)} m, BF = {_fmt(bf)} m."]
    ranges = numbers.get("force_range_exact_N")
    if ranges:
        out.append(f"Actuator forces (`constraint`, `exact` samples): F3 {_newton(ranges['F3'][0])}.."
                   f"{_newton(ranges['F3'][1])} N, F4 {_newton(ranges['F4'][0])}..{_newton(ranges['F4'][1])} N; "
                   f"undefined at the corner k = {case.k_corner} (the acceleration is an impulse).")
    corner = numbers.get("corner")
    if corner:
        spike, at_c = corner["F_paper_fd_at_spike_N"], corner["F_paper_fd_at_k_corner_N"]
        text = (f"Force spikes of the `paper-fd` input (backward differences, not the solver): at k = "
                f"{corner['k_spike_paper_fd']} after the corner F3 = {_newton(spike[0])} N, F4 = {_newton(spike[1])} N "
                f"(against {_newton(at_c[0])} N, {_newton(at_c[1])} N at k = {corner['k']})")
        start = numbers.get("startup")
        if start:
            text += (f"; at the start-up k = {start['k']} F3 = {_newton(start['F_paper_fd_N'][0])} N, "
                     f"F4 = {_newton(start['F_paper_fd_N'][1])} N")
        out.append(text + ".")
    second = numbers.get("lagrange")
    if second:
        within = "within" if second["agree"] else "DIFFER (rows fail): up to"
        out.append(f"Second derivation (`lagrange`: the tree's Lagrangian with the closures as multipliers) against "
                   f"`constraint`: F3, F4 {within} {_fmt(second['F_max_abs_N'])} N (relative "
                   f"{_fmt(second['F_max_rel']) if second['F_max_rel'] is not None else '-'}) on "
                   f"{', '.join(second['samplings'])}"
                   + (f"; T {within} {_fmt(second['T_max_abs_J'])} J of `crba`"
                      if second.get("T_max_abs_J") is not None else "") + ".")
    replay = numbers.get("replay")
    if replay:
        out.append(f"Forward replay of the exact forces (constraint dynamics, Baumgarte Kp = "
                   f"{_fmt(replay['baumgarte']['kp'])}, Kd = {_fmt(replay['baumgarte']['kd'])}): C within "
                   f"{_fmt(replay['max_c_drift_m'])} m of the path, loop-closure drift below "
                   f"{_fmt(replay['max_closure_drift_m'])} m.")
    four_six = numbers.get("four_vs_six")
    if four_six:
        jr = four_six[EXACT_READING]["Jred_max_rel_diff"]
        t = four_six.get("T_vs_crba_max_abs_J")
        out.append(f"Four elements vs six bodies: `method1-4` drops the actuators' sliding energy, up to "
                   f"{_fmt(100 * four_six['two_t_deficit_max_rel'])} % of 2T (k = {four_six['two_t_deficit_k']}); "
                   f"with `{EXACT_READING}` its Jred1..4 are lower by up to {_fmt(100 * max(jr))} %"
                   + (f"; T against `crba`: `method1-4` off by {_fmt(t['method1-4'])} J, `method1-6` by "
                      f"{_fmt(t['method1-6'])} J (round-off)" if t else "") + ".")
    return out


def findings(study: Study, case: PaperCase = PAPER) -> tuple[list[str], dict[str, Any]]:
    """The 6R2T report's sentences and their numbers, generated from the study's samples and series."""

    robot = study.robot
    model = robot.model
    arm = SixR2T.from_robot(robot)
    fd, ex = study.samples.get("paper-fd"), study.samples.get("exact")
    lines: list[str] = []
    numbers: dict[str, Any] = {}

    g, ad, ae, bf = _geometry(model)
    lines.append(f"6R2T geometry: Figure 15 is not in the paper's text, so the arm is this project's reconstruction "
                 f"(docs/paper-6r2t.md), not read from the paper: the 2R arm unchanged, actuator 3 from G = "
                 f"({_fmt(g[0])}, {_fmt(g[1])}) m on the ground to D on link 1 (AD = {_fmt(ad)} m), actuator 4 "
                 f"from E on link 1 (AE = {_fmt(ae)} m) to F on link 2 (BF = {_fmt(bf)} m); the URDF holds the "
                 "spanning tree and the closure file the two pins at D and F.")
    lines.append("6R2T coordinates: `absolute` = the four elements' angles against the x-axis (phi1, phi2, theta3 = "
                 "direction G->D, theta4 = direction E->F) with their speeds omega1..4 and accelerations eps1..4, and "
                 "quantities of the whole machine reduced to them (T, Jred1..4 = J_A*(1), J_B*(2), J_G*(3), J_E*(4)) "
                 "and the point C (xC, yC); `joint` = the actuator lengths L3 = |GD|, L4 = |EF| and the actuator "
                 "forces F3, F4 (N), the generalized forces conjugate to L3, L4 (positive = pushing). A and B are "
                 "passive.")
    lines.append("6R2T kinematics: phi1, phi2 and their derivatives come from the 2R path and IK (both samplings); "
                 "theta3, L3, theta4, L4 from closing the loops (Newton), their velocities and accelerations exactly "
                 "from the closure Jacobians (Jc v = 0, Jc a + gamma = 0), on top of whichever phi derivatives the "
                 "sampling carries.")
    if fd is not None:
        mu = np.degrees(fd.case["mu"])
        length = fd.case["L"]
        lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
        act = arm.actuator_v_index()
        numbers["transmission_deg"] = {"mu3": [float(mu[:, 0].min()), float(mu[:, 0].max())],
                                       "mu4": [float(mu[:, 1].min()), float(mu[:, 1].max())]}
        numbers["length_m"] = {"L3": [float(length[:, 0].min()), float(length[:, 0].max())],
                               "L4": [float(length[:, 1].min()), float(length[:, 1].max())]}
        lines.append(f"6R2T transmission angles along the path: mu3 (actuator 3 against link 1) "
                     f"{_fmt(mu[:, 0].min())}..{_fmt(mu[:, 0].max())} deg, mu4 (actuator 4 against link 2) "
                     f"{_fmt(mu[:, 1].min())}..{_fmt(mu[:, 1].max())} deg: far from the dead points at 0 and 180 deg "
                     f"(force lever sin(mu) >= {_fmt(np.sin(np.radians(min(mu.min(), 180 - mu.max()))))}). "
                     f"L3 = {_fmt(length[:, 0].min(), 4)}..{_fmt(length[:, 0].max(), 4)} m within its travel "
                     f"{_fmt(lo[act[0]])}..{_fmt(hi[act[0]])} m, L4 = {_fmt(length[:, 1].min(), 4)}.."
                     f"{_fmt(length[:, 1].max(), 4)} m within {_fmt(lo[act[1]])}..{_fmt(hi[act[1]])} m.")
    # actuator forces
    k_c = case.k_corner
    f_ex = {q: _series(study, q, "constraint", "", "exact") for q in ("F3", "F4")}
    f_fd = {q: _series(study, q, "constraint", "", "paper-fd") for q in ("F3", "F4")}
    if all(f_ex.values()) and all(f_fd.values()):
        ranges = {}
        for q in ("F3", "F4"):
            s = f_ex[q]
            ranges[q] = [float(s.values[s.defined].min()), float(s.values[s.defined].max())]
        numbers["force_range_exact_N"] = ranges
        lines.append(f"6R2T actuator forces (`constraint`, exact derivatives of the path, cg and RT as set): F3 "
                     f"{_newton(ranges['F3'][0])}..{_newton(ranges['F3'][1])} N, F4 {_newton(ranges['F4'][0])}.."
                     f"{_newton(ranges['F4'][1])} N; undefined at the corner k = {k_c}, where the acceleration "
                     "is an impulse.")
        k_after = k_c + 1
        at = {q: f_fd[q].values for q in ("F3", "F4")}
        i_after = int(np.flatnonzero(f_fd["F3"].k == k_after)[0])
        i_c = int(np.flatnonzero(f_fd["F3"].k == k_c)[0])
        eps = fd.eps if fd is not None else None
        numbers["corner"] = {"k": k_c, "k_spike_paper_fd": k_after,
                             "F_paper_fd_at_k_corner_N": [float(at["F3"][i_c]), float(at["F4"][i_c])],
                             "F_paper_fd_at_spike_N": [float(at["F3"][i_after]), float(at["F4"][i_after])]}
        text = (f"6R2T corner k = {k_c} (shown, not clipped): C's velocity jumps from (-{_fmt(case.c * case.fv)}, 0) to "
                f"(0, {_fmt(case.c * case.fv)}) m/s. With exact derivatives the acceleration at k = {k_c} is an "
                f"impulse, so F3, F4 do not exist there (undefined, not a number). The paper's backward differences "
                f"(eq. 17) put the jump into omega at k = {k_after} (omega_{k_after} = FV*(phi_{k_after} - "
                f"phi_{k_c}) is the first difference on the new run), so eps at k = {k_after} is FV times the "
                "velocity jump, a discrete impulse")
        if eps is not None:
            j = int(np.argmax(np.abs(eps[i_after] - eps[i_c])))
            text += f" (eps{j + 1} = {_fmt(eps[i_after, j])} rad/s^2 against {_fmt(eps[i_c, j])} at k = {k_c})"
        text += (f", and the forces there jump: F3 = {_newton(at['F3'][i_after])} N, F4 = {_newton(at['F4'][i_after])} "
                 f"N at k = {k_after} against {_newton(at['F3'][i_c])} N, {_newton(at['F4'][i_c])} N at k = {k_c}. "
                 "That is the input's impulse, not the solver's: the same constraint dynamics is exact on both "
                 "samplings (series.csv: F3, F4 of `constraint` on `paper-fd` and on `exact`).")
        if eps is not None and len(at["F3"]) > 1:
            text += (f" The start-up k = 1 is a second such spike (omega_0 = 0, so eps_1 = FV*omega_1): F3 = "
                     f"{_newton(at['F3'][1])} N, F4 = {_newton(at['F4'][1])} N.")
            numbers["startup"] = {"k": 1, "F_paper_fd_N": [float(at["F3"][1]), float(at["F4"][1])]}
        lines.append(text)
    # the second derivation of the closed loop
    second = _lagrange_agreement(study)
    if second:
        numbers["lagrange"] = second
        lines.append(f"6R2T second derivation (`constraint` vs `lagrange` rows): the spanning tree's Lagrangian, derived "
                     "from the URDF read by yourdfpy (not Pinocchio), with the two pins as Lagrange multipliers and the "
                     "dependent coordinates' positions, velocities and accelerations completed from its own closure "
                     f"kinematics, gives F3, F4 {'within' if second['agree'] else 'DIFFERING (rows fail) by up to'} "
                     f"{_fmt(second['F_max_abs_N'])} N of Pinocchio's KKT solution (relative "
                     f"{_fmt(second['F_max_rel']) if second['F_max_rel'] is not None else '-'}) on "
                     f"{', '.join(second['samplings'])}"
                     + (f", and the closed loop's T within {_fmt(second['T_max_abs_J'])} J of `crba`"
                        if second.get("T_max_abs_J") is not None else "") + ".")
    # forward replay
    if ex is not None and ex.motion is not None and "constraint" in _ran(study):
        rep = replay_for(robot, ex, settings=study.settings)
        numbers["replay"] = {"max_closure_drift_m": rep.max_closure_drift, "max_c_drift_m": rep.max_c_drift,
                             "baumgarte": {"kp": rep.baumgarte.kp, "kd": rep.baumgarte.kd}, "rhs_evaluations": rep.nfev,
                             "success": rep.success}
        lines.append(f"6R2T forward replay (`constraint`, rows xC/yC against `plan`): the exact path's "
                     "constraint-ID forces F3(t), F4(t) applied open loop by pin.constraintDynamics (A and B passive, "
                     "proximal solver for the planar pins' zero rows), integrated by DOP853 (solve_ivp's scheme; rtol 1e-10, "
                     f"atol 1e-12) on each run of the path from its exact start state, with {rep.baumgarte.describe()}: "
                     f"C stays within {_fmt(rep.max_c_drift)} m of the path and the loop-closure drift stays below "
                     f"{_fmt(rep.max_closure_drift)} m.")
    # four elements vs six bodies
    four_six = _four_vs_six(study)
    if four_six:
        numbers["four_vs_six"] = four_six
        worst = four_six["two_t_deficit_max_rel"]
        jr = four_six[EXACT_READING]["Jred_max_rel_diff"]
        om = four_six[APPENDIX_READING]["omega_max_abs_diff"]
        t_rows = {r.source: r for r in study.rows if r.quantity == "T" and r.variant == EXACT_READING
                  and r.reference == "crba" and r.sampling == "paper-fd"}
        against = ""
        if "method1-6" in t_rows and "method1-4" in t_rows:
            r6, r4 = t_rows["method1-6"], t_rows["method1-4"]
            four_six["T_vs_crba_max_abs_J"] = {"method1-4": r4.max_abs_error, "method1-6": r6.max_abs_error}
            against = (f" Against `crba` (the closed loop's 1/2 v^T M v) on the same samples, T of `method1-6` is off "
                       f"by at most {_fmt(r6.max_abs_error)} J (round-off), T of `method1-4` by "
                       f"{_fmt(r4.max_abs_error)} J (k = {r4.k_at_max}).")
        lines.append("6R2T four elements vs six bodies: `method1-4` takes each actuator as one body of variable "
                     "length (its total mass, moving centre of mass and centroidal inertia), which by Koenig's "
                     "theorem drops exactly the relative sliding energy of cylinder and rod, mu*dL^2/2 with mu = "
                     "m_cyl*m_rod/(m_cyl + m_rod). On the paper-fd samples that is up to "
                     f"{_fmt(100 * worst)} % of 2T (k = {four_six['two_t_deficit_k']}); with `{EXACT_READING}` "
                     "(J* = 2T/omega^2, the same speeds) every Jred_i of `method1-4` is lower than `method1-6`'s by "
                     "that fraction (max " + ", ".join(f"{_fmt(100 * jr[i])} %" for i in range(4))
                     + f" for i = 1..4); with the Appendix reading `{APPENDIX_READING}` omega1..4^D differ by up to "
                     + ", ".join(f"{_fmt(om[i])}" for i in range(4)) + " rad/s." + against)
    return lines, numbers


def _lagrange_agreement(study: Study) -> dict[str, Any]:
    """Largest |constraint - lagrange| on F3, F4 (N, and relative to the largest force), |crba - lagrange| on T,
    and whether every one of those rows passes (``agree``); {} when no such row compared a sample."""
    def passes(r) -> bool:
        return (r.verdict_where_defined or r.verdict) == "pass"

    forces = [r for r in study.rows if r.reference == "lagrange" and r.source == "constraint"
              and r.quantity in ("F3", "F4") and r.max_abs_error is not None]
    energy = [r for r in study.rows if r.reference == "lagrange" and r.source == "crba" and r.quantity == "T"
              and r.max_abs_error is not None]
    if not forces:
        return {}
    scale = max((float(np.max(np.abs(s.values[s.defined]))) for s in study.series
                 if s.source == "lagrange" and s.quantity in ("F3", "F4") and s.defined.any()), default=0.0)
    worst = max(r.max_abs_error for r in forces)
    return {"F_max_abs_N": worst, "F_max_rel": worst / scale if scale > 0 else None,
            "T_max_abs_J": max((r.max_abs_error for r in energy), default=None),
            "samplings": sorted({r.sampling for r in forces}), "agree": all(passes(r) for r in forces + energy)}


def _ran(study: Study) -> set[str]:
    return {s.source for s in study.series}


def _four_vs_six(study: Study) -> dict[str, Any]:
    t4 = _series(study, "T", "method1-4", EXACT_READING, "paper-fd")
    t6 = _series(study, "T", "method1-6", EXACT_READING, "paper-fd")
    if t4 is None or t6 is None:
        return {}
    ok = t6.values > 0
    deficit = np.where(ok, (t6.values - t4.values) / np.where(ok, t6.values, 1.0), 0.0)
    i = int(np.argmax(deficit))
    out: dict[str, Any] = {"two_t_deficit_max_rel": float(deficit[i]), "two_t_deficit_k": int(t6.k[i])}
    for reading in (EXACT_READING, APPENDIX_READING):
        rel, absd, omd = [], [], []
        for n in range(1, 5):
            j4 = _series(study, f"Jred{n}", "method1-4", reading, "paper-fd")
            j6 = _series(study, f"Jred{n}", "method1-6", reading, "paper-fd")
            w4 = _series(study, f"omega{n}", "method1-4", reading, "paper-fd")
            w6 = _series(study, f"omega{n}", "method1-6", reading, "paper-fd")
            both = j4.defined & j6.defined
            r = np.abs(j4.values - j6.values)[both] / np.abs(j6.values[both])
            rel.append(float(r.max()) if r.size else 0.0)
            absd.append(float(np.abs(j4.values - j6.values)[both].max()) if both.any() else 0.0)
            bw = w4.defined & w6.defined
            omd.append(float(np.abs(w4.values - w6.values)[bw].max()) if bw.any() else 0.0)
        out[reading] = {"Jred_max_rel_diff": rel, "Jred_max_abs_diff": absd, "omega_max_abs_diff": omd}
    return out


def sixr2t_study(*, model: str = "literal", cg: int = 1, rt: float | None = None, trajectory: str = "paper-path",
                 methods: Sequence[str] | None = None, references: Sequence[str] | None = None,
                 case: PaperCase = PAPER) -> Study:
    """The paper's 6R2T study: both samplings of the paper's path (module docstring).

    Raises:
        SettingsError: unknown model, cg not 0/1, a trajectory other than ``paper-path``.
    """
    if model not in ("literal", "uniform"):
        raise SettingsError(f"unknown model {model!r}: choose literal or uniform", model=model)
    if cg not in (0, 1):
        raise SettingsError(f"cg must be 0 or 1, got {cg!r}", cg=cg)
    if trajectory != "paper-path":
        raise SettingsError(f"the 6R2T arm runs the paper-path only, got {trajectory!r}", trajectory=trajectory)
    robot = load_robot("paper-6r2t", model=model)
    settings = case.settings(cg=cg, rt=rt)
    words = ("paper", "--robot", "6r2t", "--model", model, "--cg", str(cg), "--rt", repr(settings.report["rt"]),
             "--trajectory", trajectory)
    meta = ReportMeta(title=f"dynval: the paper's 6R2T arm ({model}) on {trajectory}",
                      marks=({"k": case.k_corner, "label": f"corner k = {case.k_corner}"},))
    study = run_study(StudyRequest(robot=robot, trajectory=trajectory, command="paper", settings=settings,
                                   methods=tuple(METHODS if methods is None else methods),
                                   references=tuple(REFERENCES if references is None else references),
                                   argv=words, meta=meta, case=case))
    lines, numbers = findings(study, case)
    meta = dataclasses.replace(study.meta, conventions=tuple(lines) + tuple(study.meta.conventions),
                               findings=tuple(summary_findings(study, numbers, case)) + tuple(study.meta.findings),
                               blocks={**study.meta.blocks, "sixr2t": numbers})
    return dataclasses.replace(study, meta=meta)
