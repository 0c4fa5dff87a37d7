"""Direct collocation of the swing on the full three-joint dynamics (eq. 2-9), CasADi + IPOPT.

Transcription: separated Hermite-Simpson on N intervals (``knots`` = N + 1 knot points), with
the state (theta, theta') and the accelerations theta'' as decision variables at every knot
and interval midpoint (2N + 1 collocation points). The dynamics are imposed implicitly:

    A11 theta1'' + A12 theta2'' + A13 theta3'' + W1 = 0          (passive hook, U1 = 0)
    (U2, U3) = rows 2, 3 of A(theta) theta'' + W(theta, theta')   (eq. 2-9; expressions)

at all collocation points, and the Hermite-Simpson defects link the points:

    x_{k+1} - x_k = h/6 (f_k + 4 f_m + f_{k+1}),   x_m = (x_k + x_{k+1})/2 + h/8 (f_k - f_{k+1})

with x = (theta, theta'), f = (theta', theta''). Boundary conditions: INITIAL_POSTURE at rest,
FINAL_POSTURE at rest (all three angles and velocities). At every collocation point the
motor envelope of Table 3 (linear in U and omega, see :mod:`brachiation_mj.robot.motor`) holds,
shrunk by ``margin``; a slack ``s`` (N m) on it measures the least violation reachable when
no motor-feasible swing exists. Objective: the integral of U2^2 + U3^2 (Simpson's rule), or
the paper's L1 effort, the integral of ``|U2| + |U3|`` (slack-variable form z >= +-U).

Clearance: the robot's collision capsules (read from the MJCF: arm1, torso, arm2 and hook 2's
finger) keep, at every collocation point, the distance from each bar's axis to their core
segment (the exact closest point, a C1 function of the angles) >= bar radius + capsule
radius: touching allowed, passing through not. Link 1 hangs from bar_pivot and is exempt
from it (as in the MJCF). Hook 2's finger starts touching bar_rear: the hand opens to let
go, so the finger is exempt from bar_rear during the first :data:`HOOK_WINDOW_FRACTION` of T
(0.1 s of 0.7 s), at whose end hook2_tip must be HAND2.release_distance_m (3 cm) from the bar's
axis: where the hand closes again in MuJoCo and in the task. It ends touching bar_target with no
exemption: the J hook's mouth faces the swing (the finger curls over the bar from the
trailing side), and the bar must enter it along the hand's path. Arm 2's own capsule is
never exempt. Between collocation points the resampled swing is checked
by :func:`clearance`, and the MuJoCo replay reports any real contact.

The solution is resampled to DT from the Hermite-Simpson interpolants (theta'' quadratic
through the knot/midpoint/knot values, theta' its integral, theta the integral of the
quadratic through theta'), and u is recomputed as the inverse dynamics of the resampled
(theta, theta', theta''). The passive residual (eq. 2-9's first row) is zero at the collocation
points to IPOPT's tolerance; between them, on the DT grid, it is the interpolants' error
(bounded in tests/planning/test_collocation.py).

The package: :mod:`brachiation_mj.planning.swing_options` (:class:`SwingOptions`, what every
entry point takes), :mod:`.symbolic` (eq. 2-9 on CasADi symbols), :mod:`.clearance` (capsules
and bars), :mod:`.spec` (what shapes a problem), :mod:`.problem` (the NLP), :mod:`.cache` (the
compiled solver on disk, built in the background by :mod:`.compile_worker`), :mod:`.resample`
(to DT), :mod:`.result` (a solved swing and how it is measured), :mod:`.violation` (starting
guesses, the least violation), :mod:`.played` (the envelope at the played samples),
:mod:`.fixed_time` (a fixed T), :mod:`.window` (``T="auto"``: the least-effort T and its
feasible window), :mod:`.swing_problem` (the problem of a set of options), :mod:`.search`
(``solve``, the entry point of both), :mod:`.branch` (the known solutions a fixed-T solve
starts from), :mod:`.continuation` (from a solved swing: across a neighbouring gap, and in T),
:mod:`.sequence` (``solve_sequence``: a run of T by warm-started continuation), :mod:`.line`
(``solve_line``: the atlas's unit, a line of T with the fixed-T verdicts, from neighbours along
T and the problem's branch); the public names are re-exported here. ``solve(hand=1|2, spacing=,
height=, tilt=, dock_time_s=)`` plans either hand across any reachable gap, the body hanging or
turned at either end (:mod:`brachiation_mj.planning.gaps`).
"""

from __future__ import annotations

from brachiation_mj.planning.collocation.clearance import (
    HOOK_WINDOW_FRACTION,
    Capsule,
    bar_positions,
    clearance,
    clearance_geometry,
)
from brachiation_mj.planning.collocation.continuation import (
    GAP_MAX_SOLVES,
    GAP_STEPS,
    POLISH_MARGINS,
    solve_by_continuation,
    solve_near,
    violation_by_continuation,
)
from brachiation_mj.planning.collocation.line import (
    LINE_PARTS,
    LineStart,
    line_start,
    solve_line,
    solve_line_run,
)
from brachiation_mj.planning.collocation.problem import (
    CACHE_MODES,
    DOCK_FRACTION,
    DOCK_SPEED,
    OBJECTIVES,
    WARM_START_OPTIONS,
    CollocationProblem,
    Objective,
    problem,
)
from brachiation_mj.planning.collocation.resample import resample
from brachiation_mj.planning.collocation.result import (
    CLEARANCE_TOL_M,
    ENVELOPE_TOL,
    CollocationResult,
    ScanPoint,
)
from brachiation_mj.planning.collocation.search import solve
from brachiation_mj.planning.collocation.sequence import (
    SequencePoint,
    least_effort_swing,
    solve_sequence,
)
from brachiation_mj.planning.collocation.spec import ProblemSpec
from brachiation_mj.planning.collocation.symbolic import bias_forces_sx, mass_matrix_sx
from brachiation_mj.planning.collocation.violation import CONTINUATION_START, T_STEP, least_violation
from brachiation_mj.planning.collocation.window import WINDOW_TOL
from brachiation_mj.planning.swing_options import (
    DEFAULT_KNOTS,
    DOCK_TIME_S,
    T_SEARCH_RANGE,
    SwingOptions,
    check_dock_time,
    check_swing_time,
)

__all__ = [
    "CACHE_MODES",
    "CONTINUATION_START",
    "DEFAULT_KNOTS",
    "DOCK_FRACTION",
    "DOCK_SPEED",
    "DOCK_TIME_S",
    "ENVELOPE_TOL",
    "GAP_MAX_SOLVES",
    "GAP_STEPS",
    "HOOK_WINDOW_FRACTION",
    "OBJECTIVES",
    "POLISH_MARGINS",
    "CLEARANCE_TOL_M",
    "T_SEARCH_RANGE",
    "T_STEP",
    "WARM_START_OPTIONS",
    "WINDOW_TOL",
    "Capsule",
    "CollocationProblem",
    "CollocationResult",
    "Objective",
    "ProblemSpec",
    "ScanPoint",
    "SwingOptions",
    "LINE_PARTS",
    "LineStart",
    "SequencePoint",
    "bar_positions",
    "bias_forces_sx",
    "check_dock_time",
    "check_swing_time",
    "clearance",
    "clearance_geometry",
    "least_effort_swing",
    "least_violation",
    "line_start",
    "mass_matrix_sx",
    "problem",
    "resample",
    "solve",
    "solve_by_continuation",
    "solve_line",
    "solve_line_run",
    "solve_near",
    "solve_sequence",
    "violation_by_continuation",
]
