"""The paper's reported values that the model must reproduce: Grübler's eq. (2) per movement
stage (7/7 with n = 10, p = 10; 7/6 with n = 10, p = 10; 6/6 with n = 11, p = 12), their
actuation class, and their consistency with the engine's stage-1 model.

(The paper's critical friction coefficients are documented as not reproducible,
AMBIGUITIES.md, and are deliberately not a target here.)"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from engine.errors import ParameterError
from engine.mobility import (
    STAGES,
    StageMobility,
    grubler,
    mobility_table,
    stage_mobility,
)
from engine.model import full_model, reduced_model
from engine.params import JOINT_NAMES, Scenario
from engine.stage1 import ACTUATED, ACTUATOR_NAMES

#: Paper, "Stages of Movement": (stage, n, p, mobility, actuated, class).
PAPER = [
    (1, 10, 10, 7, 7, "fully-actuated"),
    (2, 10, 10, 7, 6, "under-actuated"),
    (3, 11, 12, 6, 6, "fully-actuated"),
]


@pytest.mark.parametrize(("stage", "n", "p", "m", "actuated", "cls"), PAPER)
def test_paper_mobility_numbers(stage, n, p, m, actuated, cls) -> None:
    s = stage_mobility(stage)
    assert (s.stage, s.n, s.p, s.d) == (stage, n, p, 3)
    assert s.f == (1,) * p  # f_i = 1 for every joint
    assert s.dof == m == 3 * (n - p - 1) + p  # eq. (2) with f_i = 1
    assert s.actuated == actuated
    assert s.actuation_class == cls


def test_grubler_textbook_mechanisms() -> None:
    """Eq. (2) on mechanisms with known mobility."""
    assert grubler(4, 4) == 1  # planar four-bar
    assert grubler(5, 5) == 2  # planar five-bar
    assert grubler(3, 3) == 0  # triangle: a structure
    assert grubler(2, 1) == 1  # one link on a revolute
    assert grubler(10, 9) == 9  # the open 9-joint chain of eq. (1)
    assert grubler(7, 7, d=6) == 1  # a spatial single-loop 7R linkage
    assert grubler(2, 1, d=6, f=(3,)) == 3  # a spherical joint
    assert grubler(4, 4, f=(1, 1, 1, 2)) == 2  # a pin-in-slot joint adds one


def test_the_open_chain_minus_the_tip_constraints() -> None:
    """Stage 1: the 9-DOF model with the crutch tip pinned (2 constraints, eq. 14) has
    9 − 2 = 7 DOF, the Grübler mobility; the actuated joints are exactly those of E (eq. 19)."""
    model = full_model(Scenario())
    s = stage_mobility(1)
    assert model.ndof - 2 == s.dof
    assert tuple(JOINT_NAMES[i] for i in ACTUATED) == s.actuated_joints
    assert len(ACTUATOR_NAMES) == s.actuated
    passive = set(JOINT_NAMES) - set(s.actuated_joints)
    assert passive == {"theta1l", "theta4"}  # stance ankle and lower back


def test_stage2_under_actuation_matches_the_reduced_model() -> None:
    """Stage 2 lacks one actuator (7 − 6); the reduced model (θ4, θ5, d6) with only τ5, f6
    actuated lacks the same one: the passive lower back."""
    s = stage_mobility(2)
    red = reduced_model(Scenario(), np.zeros(2), 0.0)
    assert s.dof - s.actuated == red.ndof - 2 == 1
    assert "theta4" not in s.actuated_joints and "theta4" in red.joint_names
    assert {"theta1l", "theta1r"}.isdisjoint(s.actuated_joints)  # both ankles passive


def test_stage_contents() -> None:
    s1, s2, s3 = STAGES
    assert s1.links[0] == s2.links[0] == s3.links[0] == "ground"
    assert "crutch_tip" in s1.joints and "crutch_tip" not in s2.joints
    assert "crutch_tip" in s3.joints
    assert "theta1r" in s1.actuated_joints and "theta1l" not in s1.actuated_joints
    assert s2.actuated_joints == s3.actuated_joints
    assert len(set(s3.links)) == s3.n and len(set(s3.joints)) == s3.p  # no duplicates


def test_to_dict_is_json_and_carries_the_contract_keys() -> None:
    rows = json.loads(json.dumps(mobility_table()))
    assert [(r["stage"], r["n"], r["p"], r["dof"], r["actuated"], r["class"]) for r in rows] == [
        (s, n, p, m, a, c) for s, n, p, m, a, c in PAPER
    ]
    for r, s in zip(rows, STAGES, strict=True):
        assert r == s.to_dict()
        assert r["d"] == 3 and len(r["f"]) == r["p"] and len(r["links"]) == r["n"]
        assert len(r["actuated_joints"]) == r["actuated"]


def test_stage_mobility_is_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        STAGES[0].stage = 4  # type: ignore[misc]


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: grubler(-1, 2), "mobility.n"),
        (lambda: grubler(4, 4.0), "mobility.p"),
        (lambda: grubler(4, 4, d=2), "mobility.d"),
        (lambda: grubler(4, 4, f=(1, 1, 1)), "mobility.f"),
        (lambda: grubler(4, 4, f=(1, 1, 1, 0)), "mobility.f[3]"),
        (lambda: grubler(4, 4, f=(1, 1, 1, 4)), "mobility.f[3]"),
        (lambda: stage_mobility(4), "stage"),
        (
            lambda: StageMobility(1, "x", ("ground", "a"), ("j",), (1,), ("k",)),
            "mobility.actuated_joints",
        ),
    ],
)
def test_invalid_input_names_the_field(call, field: str) -> None:
    with pytest.raises(ParameterError) as info:
        call()
    assert info.value.field == field
