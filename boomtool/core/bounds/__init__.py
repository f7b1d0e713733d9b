"""Cycle-time lower bounds for a straight tip segment (issue 8).

Three figures per segment, all in seconds, all computed from the joint speed limits (direction
dependent: ``speed_pos`` while a joint's coordinate grows, ``speed_neg`` while it shrinks), the
commanded tip speed and, where the spec has one, the shared pump flow:

1. **Fixed schedule** (:func:`fixed_schedule_bound`). The schedule fixes the joint path: along
   the segment d3 = d3_schedule(r, z), (θ1, θ2) from the knuckle-up inverse kinematics, θ0 from
   the segment itself. Its path derivative q'(s) = dq/ds [rad/m, m/m] comes from the law
   (A (θ1', θ2')ᵀ = x' − j3 d3', d3' = f r' + g z', A the first two columns of the Jacobian).
   At a tip speed v the joints move at q'·v, so the fastest feasible tip speed at s is
   v_max(s) = min( min_i lim_i / |q_i'| , Q / Σ_i D_i |q_i'| ) with lim_i = speed_pos where
   q_i' > 0 and speed_neg where q_i' < 0, and D_i the displacement in that direction. The time
   is ∫ ds / min(speed, v_max) (``time_s``, comparable with a simulation at that speed) and
   ∫ ds / v_max (``uncapped_time_s``, the boom's own limit). This is the time of a controller
   that tracks the schedule exactly; boomtool's controller lets d3 lag behind the schedule
   while the extension is saturated, and so it can beat this figure (the schedule-free bound
   is the one no controller can beat). Braking-zone tapers are left out of both bounds: they
   only slow a motion down.

   With acceleration limits (``JointSpec.accel_max``) ``accel_time_s`` adds them by a
   forward-backward pass in x = ṡ² (a time-optimal path parametrisation): q̈ = q' s̈ + q'' ṡ²,
   −a_i ≤ q̈_i ≤ a_i is linear in (u = s̈, x) at each node; s̈ is taken constant between nodes
   (x_{k+1} = x_k + 2 Δs u_k, constraints evaluated at node k). Assumptions: the tip is at rest
   at both ends of the segment (a corner of a polyline path needs ṡ = 0 for the joint velocity
   to stay continuous), and q'' comes from finite differences of q'. It converges as n grows but
   is a discretisation, not a certified bound.

2. **Schedule-free** (:func:`schedule_free_bound`). The fastest traversal over *every* extension
   trajectory that keeps the tip on the segment within the joint limits, by dynamic programming
   over path nodes s_0 < ... < s_{N−1} × d3 cells. Why the result is a lower bound:

   - *Path discretisation.* Let a feasible motion reach s_k first at time t_k. Between t_k and
     t_{k+1} every joint must cover at least its net displacement Δq_i, and a joint moving up
     at most at speed_pos needs Δt ≥ Δq_i / speed_pos (speed_neg for a net move down); the tip
     needs Δt ≥ Δs / speed. The pump delivers Q Δt ≥ Σ_i ∫ D_i(q_i) |q̇_i| dt, and a continuous
     q_i(t) from q_a to q_b crosses every level between them, so ∫ D_i |q̇_i| dt ≥
     |∫_{q_a}^{q_b} D_i(q) dq| (D⁺ for a net move up, D⁻ down). Each of these is necessary, so
     Δt_k ≥ max(Δs/speed, max_i |Δq_i|/lim_i, Σ_i V_i / Q), whatever the joints do in between:
     straight-line joint motion between nodes is a relaxation, and the sum over steps is a
     lower bound.
   - *The d3 grid.* The extension range is cut into ``n_d3`` equal cells; the true motion's d3 at
     node k lies in some cell. For each (node, cell) the inverse kinematics at ``substeps`` d3
     values across the cell (ends included) give a box [lo, hi] of each joint's values over the
     cell; the DP charges a transition the *gap* between the two boxes (0 where they overlap),
     i.e. max(|Δq_i| − δ_a − δ_b, 0) with δ the half-widths: the most that rounding d3 to its
     cell can change each joint. The flow uses the integral of D over the gap only. So the
     true motion's cell sequence is a path in the DP graph whose cost is at most the motion's
     time, and the DP minimum is a lower bound. A cell is feasible where any of its sample
     points is reachable within the limits (and, with a capacity floor, keeps the capacity).
     Halving the cells nests them: every box shrinks, every cost grows, so the bound is
     monotone non-decreasing under that refinement (for a fixed path grid). The rounding slack
     is about h·|∂q/∂d3| per step however short the step, so finer path grids need finer d3
     grids (n_d3 ∝ n_s² converges); a fine path grid on a coarse d3 grid gives a valid but
     weak bound.
   - *Displacements.* Each D_i is taken to depend on q_i alone (true of the cylinder geometry of
     :mod:`boomtool.core.hydraulics` and of given constants; checked at run time). The integral of D
     is a lower Riemann sum (cell minimum of its two ends) on a fine grid: a cylinder's lever
     |a b sin γ / ℓ| has a single interior extremum per half turn, a maximum, so the minimum of
     D over a grid cell is at one of its ends (except at a dead centre, lever 0, where the
     error is below one fine cell's worth).

   - *Chaining across a cycle* (:func:`cycle_schedule_free_bound`). Summing the segments'
     bounds lets d3 jump at every waypoint; a real motion's d3 is continuous, so its value at
     the waypoint ending segment k is its value starting segment k + 1. Every segment uses the
     same cells (the extension's range cut into ``n_d3`` equal cells) and the last node of
     segment k is the first node of segment k + 1 (the same tip point), so the chained graph
     joins cell c at the one to cell c at the other; the motion's cell sequence over the whole
     cycle is a path in it, each step charged at most the motion's time for that step as
     above, and its first state is known: with a given start only the cell(s) containing the
     start's d3 are entered at cost 0, their box at the first node being the start's exact
     joint state (which the motion has), so the chained minimum is a lower bound of the cycle's
     time. It is at least the sum of the segments' own minima (each part of a chained path is
     a path of its segment's graph), and a given start only removes entries.

   The residual approximations are geometric, not of the bound's logic: the joint boxes come
   from ``substeps`` samples (exact where θ(d3) is monotone over a cell, which holds except
   very close to the boom joint), and feasibility is sampled at the same points.

3. **Hydraulic flow.** Both bounds respect the pump (``spec.hydraulics.pump_flow`` [m³/s]);
   with ``spec.hydraulics`` None there is no flow limit.

Segments are sampled as :mod:`boomtool.core.simulate` drives them: a straight line between (r, 0, z)
points in the slewing plane for planar cycles, a straight 3-D line between (x, y, z) points with
slewing for cycles with slew angles (:func:`segment_path`).
"""

from boomtool.core.bounds.cycle import CycleBounds, SegmentBounds, cycle_bounds
from boomtool.core.bounds.fixed import FixedScheduleBound, fixed_schedule_bound
from boomtool.core.bounds.free import (
    FLOW_GRID,
    MAX_NODES,
    MIN_NODES,
    NODE_SPACING,
    ScheduleFreeBound,
    default_nodes,
    schedule_free_bound,
    step_times,
)
from boomtool.core.bounds.free_cycle import (
    CycleFreeBound,
    cycle_schedule_free_bound,
    simulator_start_d3,
)
from boomtool.core.bounds.paths import (
    LIMIT_TOL,
    RATE_EPS,
    CapacityFn,
    Point,
    SegmentPath,
    cycle_points,
    segment_path,
)
from boomtool.core.bounds.topp import topp_time
from boomtool.core.errors import BoundsError

__all__ = ["FLOW_GRID", "LIMIT_TOL", "MAX_NODES", "MIN_NODES", "NODE_SPACING", "RATE_EPS",
           "BoundsError", "CapacityFn", "CycleBounds", "CycleFreeBound", "FixedScheduleBound",
           "Point", "ScheduleFreeBound", "SegmentBounds", "SegmentPath", "cycle_bounds",
           "cycle_points", "cycle_schedule_free_bound", "default_nodes", "fixed_schedule_bound",
           "schedule_free_bound", "segment_path", "simulator_start_d3", "step_times", "topp_time"]
