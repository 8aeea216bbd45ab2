"""The front door: a user's tolerance reaches every reference and every row; every series' source is the
registry id of what made it; the canonical command reproduces the request."""

from __future__ import annotations

import dataclasses

import pytest

from dynval.metrics import Tolerance
from dynval.references import REFERENCES
from dynval.study import StudyRequest, canonical_command, run_study

TIGHT = Tolerance(torque=1e-9, force=2e-9, inertia=3e-9, speed=4e-9, acceleration=5e-9, length=6e-9, energy=7e-9,
                  other=8e-9)


@pytest.fixture(scope="module")
def spied():
    """The paper's 6R2T study (every reference kind: constraint with its replay, lagrange loops, crba, premise)
    and the 2R study, with each reference's entry wrapped to record the settings it was handed."""
    seen: dict[str, list] = {}
    mp = pytest.MonkeyPatch()
    for rid, ref in list(REFERENCES.items()):
        def spy(robot, samples, *, settings, _entry=ref.entry, _rid=rid):
            seen.setdefault(_rid, []).append(settings)
            return _entry(robot, samples, settings=settings)

        mp.setitem(REFERENCES, rid, dataclasses.replace(ref, entry=spy))
    try:
        studies = [run_study(StudyRequest(robot=name, trajectory="paper-path", tolerance=TIGHT, methods=methods))
                   for name, methods in (("paper-6r2t", ("method1-4",)), ("paper-2r", ("kinetostatics",)))]
    finally:
        mp.undo()
    return studies, seen


def test_the_users_tolerance_reaches_every_reference(spied):
    studies, seen = spied
    assert {"constraint", "lagrange", "crba", "premise", "rnea", "aba-replay"} <= set(seen)
    for rid, calls in seen.items():
        assert calls and all(s.tolerance == TIGHT for s in calls), rid


def test_every_row_is_judged_by_the_users_tolerance_or_a_wider_error_bar(spied):
    studies, _ = spied
    for study in studies:
        assert study.tolerance == TIGHT
        for r in study.rows:
            assert r.tolerance >= TIGHT.for_unit(r.unit), (r.quantity, r.source, r.reference)
        assert any(r.tolerance == TIGHT.for_unit(r.unit) and r.unit == "N" for r in study.rows)


def test_every_series_source_is_a_registry_id_or_the_target_source(spied):
    from dynval.methods import METHODS
    from dynval.metrics import TARGET_SOURCE

    studies, _ = spied
    for study in studies:
        assert {s.source for s in study.series} <= set(METHODS) | set(REFERENCES) | {TARGET_SOURCE}


def test_the_canonical_command_names_what_the_request_says():
    request = StudyRequest(robot="ur5", trajectory="reach.yaml", methods=("method1",), references=("rnea",),
                           gravity="0,0,-9.8", load="tool0:1,2,3", allow_limits=True)
    assert canonical_command(request) == ("dynval validate ur5 --trajectory reach.yaml --methods method1 "
                                          "--references rnea --allow-limits --gravity 0.0,0.0,-9.8 "
                                          "--load tool0:1.0,2.0,3.0")
    compare = dataclasses.replace(request, command="compare", methods=None, references=None)
    assert canonical_command(compare, sampling="exact").startswith("dynval compare ur5 --trajectory reach.yaml "
                                                                   "--sampling exact")


def test_a_tight_length_tolerance_makes_the_constraint_replay_estimate_its_own_error():
    """The constraint reference checks its replay against the study's length tolerance (it used a default
    Tolerance() of its own): C drifts by ~2e-12 m on a 1 s reach of the 6R2T arm (the paper's path: ~1e-12 m,
    three times the CPU), so a 1e-15 m tolerance asks for the second, tighter run and the target rows carry
    its error bar; the default 1e-6 m does not."""
    reach = {"kind": "quintic", "name": "reach", "duration": 1.0, "samples": 21, "samplings": ["exact"],
             "start": {"joint_L3": 1.75, "joint_L4": 3.3}, "goal": {"joint_L3": 2.8, "joint_L4": 2.97}}

    def target_rows(tolerance):
        study = run_study(StudyRequest(robot="paper-6r2t", trajectory=reach, methods=(),
                                       references=("constraint",), tolerance=tolerance))
        return [r for r in study.rows if r.kind == "target" and r.quantity in ("xC", "yC")]

    default, tight = target_rows(Tolerance()), target_rows(Tolerance(length=1e-15))
    assert default and tight
    assert all(r.tolerance == 1e-6 and not r.note for r in default)
    assert all(r.tolerance > 1e-15 and r.note for r in tight)
