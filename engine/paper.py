"""The paper's reported values, carried beside ours (``paper`` in the result contract).

Source: shared/paper/exoskeleton-robotic-crutches.md — the critical friction coefficients of
eq. (22) (μ ≥ 0.2878 at the crutch tip, μ ≥ 0.1197 at the stance foot), the stage-1 text
("positive normal force", peak efforts "< 1 % of the smallest bound"), fig. 11 (stage 2 within
the bounds, legs welded), fig. 12 (the time-scaling point inside the eq. (32) region) and the
mobility of eq. (2) per stage.
"""

from __future__ import annotations

PAPER = {
    "mu_crutch": 0.2878,
    "mu_foot": 0.1197,
    "lambda_n_positive": True,
    "stage1_peak_fraction_of_smallest_bound": 0.01,
    "stage2_within_bounds": True,
    "region_inside": True,
    "mobility": [
        {"stage": 1, "dof": 7, "actuated": 7},
        {"stage": 2, "dof": 7, "actuated": 6},
        {"stage": 3, "dof": 6, "actuated": 6},
    ],
}
