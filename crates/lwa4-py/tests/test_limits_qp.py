"""Hard limits (docs/design.md §13): the controller's saturation in the null space (SNS,
Flacco, De Luca & Khatib 2015, generalised to the torque rows ``C = [I; M]``) checked
against an independent QP (numpy + ``qpsolvers`` with Clarabel, from PyPI) on the same
random states.

For each state the limited controller (``limits="enforce"``) reports its bounds
(``qdd_lower ≤ q̈ ≤ qdd_upper``, ``mqdd_lower ≤ M q̈ ≤ mqdd_upper``) and its task scale
``s``; the unlimited controller gives the command ``q̈₀`` and so the task ``a = J q̈₀``.
The QP, over ``(q̈, s)``, maximises ``s ∈ [0, 1]`` subject to ``J q̈ = s a`` and every
bound — the largest task scale any command inside the limits allows.

Checked: the command and torque satisfy every bound; inside the bounds already, ``τ`` is
bitwise the unlimited controller's; SNS and the QP give the same feasibility verdict;
SNS never claims more than the QP's best scale; they agree on the scale within 0.01 at
every state and within 1e-6 at all but a small, reported share (measured: 212 of 225
constrained states on the LWA4D limits, largest gap 0.001; 172 of 206 on the derated arm,
largest gap 0.006): SNS saturates greedily, one row at a time, and can stop short of the
optimum.
"""

import numpy as np
import pytest

import lwa4
from lwa4 import objectives as ob

qpsolvers = pytest.importorskip("qpsolvers")
sparse = pytest.importorskip("scipy.sparse")

Q0 = np.array(lwa4.LWA4_Q0)
# Efforts below what fast motions ask (joint 2 just above gravity), so the torque rows bind.
DERATED = np.array([20.0, 25.0, 6.0, 8.0, 2.0, 1.0, 0.5])
SCALE_TOL = 1e-6


def best_scale(j, m, a, lo, hi, mlo, mhi):
    """The QP: max s ∈ [0, 1] with J q̈ = s a, lo ≤ q̈ ≤ hi, mlo ≤ M q̈ ≤ mhi (None when
    no s is feasible). A 1e-9 ridge on q̈ keeps the QP strictly convex."""
    n = len(lo)
    p = sparse.diags(np.r_[np.full(n, 1e-9), 1e-9], format="csc")
    q = np.r_[np.zeros(n), -1.0]
    rows, h = [], []
    for i in range(n):
        if np.isfinite(mhi[i]):
            rows.append(np.r_[m[i], 0.0])
            h.append(mhi[i])
        if np.isfinite(mlo[i]):
            rows.append(np.r_[-m[i], 0.0])
            h.append(-mlo[i])
    g = sparse.csc_matrix(np.array(rows)) if rows else None
    h = np.array(h) if rows else None
    aeq = sparse.csc_matrix(np.c_[j, -a])
    lb = np.r_[np.where(np.isfinite(lo), lo, -1e12), 0.0]
    ub = np.r_[np.where(np.isfinite(hi), hi, 1e12), 1.0]
    x = qpsolvers.solve_qp(p, q, g, h, aeq, np.zeros(3), lb, ub, solver="clarabel", tol_gap_abs=1e-10,
                           tol_gap_rel=1e-10, tol_feas=1e-10)
    return None if x is None else float(x[-1])


def controllers(robot):
    traj = lwa4.ReferenceTrajectory(robot, Q0)
    kw = dict(objective=ob.Singularity(50), model="full")
    return lwa4.Controller(robot, traj, **kw), lwa4.Controller(robot, traj, limits="enforce", **kw)


def excess(x, lo, hi):
    """Largest excess of x beyond [lo, hi], relative to the bounds' size."""
    return float(np.max(np.maximum(np.maximum(x - hi, lo - x), 0.0) / (1.0 + np.maximum(abs(lo), abs(hi)))))


def test_limits_argument_and_diagnostics():
    r = lwa4.Robot.lwa4()
    free, lim = controllers(r)
    assert free.limits == "measure" and lim.limits == "enforce"
    with pytest.raises(lwa4.Error):
        lwa4.Controller(r, lwa4.ReferenceTrajectory(r, Q0), limits="clamp")
    _, d = free.step(0.0, Q0, np.zeros(7))
    assert np.isinf(d["qdd_upper"]).all() and d["task_scale"] == 1.0 and d["limits_feasible"]
    _, d = lim.step(0.0, Q0, np.zeros(7))
    assert np.isfinite(d["qdd_upper"]).all() and np.isfinite(d["mqdd_upper"]).all()


@pytest.mark.parametrize("derated", [False, True], ids=["lwa4_limits", "derated_effort"])
def test_sns_matches_a_qp_at_random_states(derated):
    r = lwa4.Robot.lwa4()
    if derated:
        for i, e in enumerate(DERATED):
            r.set_limits(i, effort=float(e))
    free, lim = controllers(r)
    lower, upper, vmax, effort = r.lower_limits, r.upper_limits, r.velocity_limits, r.effort_limits
    rng = np.random.default_rng(12 + derated)
    gaps = []
    counts = dict(inside=0, kept=0, scaled=0, infeasible=0, overloaded=0, torque=0, agree=0, differ=0)
    for k in range(300):
        near = k % 4 == 0
        if near:  # at the path's start: mostly nothing binds
            q, qd, t = Q0 + rng.uniform(-1e-4, 1e-4, 7), rng.uniform(-1e-3, 1e-3, 7), 0.0
        else:
            q = 0.95 * rng.uniform(lower, upper)
            qd = rng.uniform(-vmax, vmax) * rng.choice([0.05, 0.3, 0.9])
            t = rng.uniform(0.0, 20.0)
        tau0, d0 = free.step(t, q, qd)
        tau, d = lim.step(t, q, qd)
        lo, hi, mlo, mhi = d["qdd_lower"], d["qdd_upper"], d["mqdd_lower"], d["mqdd_upper"]
        qdd0, qdd = d0["qdd_ref"], d["qdd_ref"]
        m = r.mass_matrix(q)
        j = r.jacobian(q)[:3]
        # The command: every torque within its effort, always — infeasible states too (the
        # torque rows first: M q̈ clamped into them, q̈ solved from it), including those
        # where gravity and Coriolis alone exceed an effort (q̈ = 0 outside the rows).
        assert (np.abs(tau) <= effort * (1 + 1e-9)).all(), k
        counts["overloaded"] += not np.all((mlo <= 0.0) & (0.0 <= mhi))
        if np.all((lo <= qdd0) & (qdd0 <= hi)) and np.all((mlo <= m @ qdd0) & (m @ qdd0 <= mhi)):
            # Unconstrained inside the bounds: bitwise unchanged.
            assert d["task_scale"] == 1.0 and d["saturated"] == 0
            assert tau.tobytes() == tau0.tobytes(), k
            counts["inside"] += 1
            continue
        a = j @ qdd0
        s_qp = best_scale(j, m, a, lo, hi, mlo, mhi)
        assert (s_qp is not None) == d["limits_feasible"], f"state {k}: QP {s_qp}, SNS {d}"
        if s_qp is None:
            counts["infeasible"] += 1
            continue
        # A feasible SNS command satisfies every bound and meets J q̈ = s a.
        assert excess(qdd, lo, hi) == 0.0, k
        assert excess(m @ qdd, mlo, mhi) <= 1e-9, k
        s = d["task_scale"]
        assert np.linalg.norm(j @ qdd - s * a) <= 1e-8 * (1 + np.linalg.norm(a) + np.linalg.norm(qdd)), k
        assert s <= s_qp + SCALE_TOL, f"state {k}: SNS s = {s} beyond the QP's best {s_qp}"
        counts["kept" if s == 1.0 else "scaled"] += 1
        counts["torque"] += d["saturated_torques"] > 0
        counts["agree" if abs(s - s_qp) <= SCALE_TOL else "differ"] += 1
        gaps.append(s_qp - s)
    gaps = np.array(gaps)
    print(counts, f"gap s_QP − s_SNS: median {np.median(gaps):.2e}, 90 % {np.quantile(gaps, 0.9):.3f}, max {gaps.max():.3f}")
    assert counts["inside"] > 20 and counts["scaled"] > 20, counts
    if derated:
        assert counts["torque"] > 20, counts
    # SNS's greedy order: the share of states below the QP's optimum, measured (see the
    # module docs): 1 in 10 on the LWA4D limits, 1 in 5 on the derated arm at most.
    share = 5 if derated else 10
    assert gaps.max() <= 0.01, gaps.max()
    assert counts["differ"] * share <= counts["agree"] + counts["differ"], counts
