"""Movement stage 2: the under-actuated crutch swing, eqs. (23)–(29).

The legs are frozen at the stage-1 final pose (A22), leaving q = (θ4, θ5, d6) with θ4 passive.
Along the geometric path q(s) (eqs. 11–12, s = nominal time, A18) eq. (25) reads

    a(s)·s̈ + b(s)·ṡ² + c(s) = (τ4, τ5, f6),  c = ID(q, 0, 0), a = ID(q, 0, q′) − c,
    b = ID(q, q′, q″) − c                                            (toppra's coefficients)

and its θ4 row (τ4 = 0) is eq. (27): A·s̈ + B·ṡ² + C = 0 with A, B, C = a₀, b₀, c₀ (A17).
With w = ṡ², eq. (27) is the linear ODE dw/ds = −2(B·w + C)/A, so w(s) = α(s)·w0 + β(s) and
τ5, f6 are affine in w0 = ṡ0²: the feasible ṡ0 interval is exact (``method="exact"``). The
paper's shooting search on eq. (28) is kept as ``method="shooting"``.

The package, in the order of the computation: ``path`` (q(s) and the coefficients),
``affine`` (eq. 27 integrated, the time law), ``constraints`` (toppra's a, b, c, F, g entries
and their bounds on w0), ``exact`` (the interval), ``shooting`` (the paper's search),
``reachability`` (TOPP-RA for a free time law, N-J5), ``simulation`` (eq. 29), ``result`` and
``solve`` (``stage2_solution`` with its tables of methods and time laws).
"""

from .affine import Affine, affine_solution, saddle_solution, time_law
from .constraints import (
    FEET_RULES,
    Bound,
    Constraint,
    Row,
    actuator_bounds,
    actuator_constraints,
    band,
    feet_bounds,
    feet_constraint,
    lumbar_constraint,
    stacked_bounds,
)
from .exact import (
    SADDLE_BAND,
    Interval,
    Limit,
    choose_sdot0,
    exact_interval,
    intersect,
    interval_of,
    point_interval,
)
from .path import Coefficients, Path, Stage2Setup, coefficients, stage2_setup
from .result import DemandMotion, GridSolution, Stage2Result, Transition, transition
from .shooting import SHOOTING_SDOT_LIMIT, shooting_feasible, shooting_interval
from .simulation import _OneSample, simulate
from .solve import (
    CONTACTS,
    METHODS,
    TIME_LAWS,
    Method,
    demand_motion,
    stage2_analysis,
    stage2_solution,
)

__all__ = [
    "CONTACTS",
    "FEET_RULES",
    "Method",
    "Row",
    "METHODS",
    "SADDLE_BAND",
    "SHOOTING_SDOT_LIMIT",
    "TIME_LAWS",
    "Affine",
    "Bound",
    "Coefficients",
    "Constraint",
    "DemandMotion",
    "GridSolution",
    "Interval",
    "Limit",
    "Path",
    "Stage2Result",
    "Stage2Setup",
    "Transition",
    "_OneSample",
    "actuator_bounds",
    "actuator_constraints",
    "affine_solution",
    "band",
    "choose_sdot0",
    "coefficients",
    "demand_motion",
    "exact_interval",
    "feet_bounds",
    "feet_constraint",
    "interval_of",
    "intersect",
    "lumbar_constraint",
    "point_interval",
    "saddle_solution",
    "shooting_feasible",
    "shooting_interval",
    "simulate",
    "stacked_bounds",
    "stage2_analysis",
    "stage2_setup",
    "stage2_solution",
    "time_law",
    "transition",
]
