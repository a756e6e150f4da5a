"""Pickling: a Scenario, an objective, a Sphere and a Sweep round-trip exactly (equal values,
and runs bit for bit the same), so Ray tasks and multiprocessing can carry them."""

from __future__ import annotations

import pickle

import numpy as np

import lwa4


def test_a_scenario_pickles_exactly_and_runs_the_same_bits():
    s = lwa4.scenario("obstacle_moving").replace(duration=0.2, dt=1 / 3 * 1e-3, record_interval=1e-3)
    s.q0 = np.radians([0.1, -25.3, 0.7, -35.01, 1e-9, 0.3, -0.2])
    back = pickle.loads(pickle.dumps(s))
    assert back == s and back.to_json() == s.to_json()
    a, b = lwa4.run(s), lwa4.run(back)
    for k in ("q", "qd", "tau", "e", "clearance"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
        assert getattr(a, k).tobytes() == getattr(b, k).tobytes(), k


def test_objectives_and_spheres_pickle_to_their_class_and_exact_parameters():
    sphere = lwa4.Sphere([0.1, 0.2 / 3, 0.3], radius=0.05, velocity=[0.0, -0.04, 1e-17])
    objectives = [
        lwa4.objectives.Singularity(k=50 / 7),
        lwa4.objectives.ImpactForce(k=30.1, u=[1 / 3, 2 / 3, 2 / 3], maximize=False),
        lwa4.objectives.Obstacles([sphere], vm=5.5),
        lwa4.objectives.JointMotion(),
    ]
    for o in objectives:
        back = pickle.loads(pickle.dumps(o))
        assert type(back) is type(o) and back.to_dict() == o.to_dict(), o
        r = lwa4.Robot.lwa4()
        f, g, gd = o.evaluate(r, lwa4.LWA4_Q0, [0.1] * 7, 0.3)
        f2, g2, gd2 = back.evaluate(r, lwa4.LWA4_Q0, [0.1] * 7, 0.3)
        assert np.array_equal(g, g2) and np.array_equal(gd, gd2) and (f == f2 or (np.isnan(f) and np.isnan(f2)))
    back = pickle.loads(pickle.dumps(sphere))
    assert back == sphere and back.to_dict() == sphere.to_dict()
