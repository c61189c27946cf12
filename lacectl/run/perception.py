"""What a policy sees of the lace: the simulator's keypoints, or a camera's estimate of them.

A `Variation` (lacectl.task.randomization) with keypoint noise or drop makes each observation's 55 keypoints
an estimate: each visible keypoint off by Gaussian noise, each missing one filled in by linear interpolation
(along the lace's arc length) between the nearest visible estimates, held at the ends. The policy gets that
observation, and a view of the system whose `point_on_lace` is the true point moved by the estimate's error
there (interpolated between the keypoints), so a closed-loop policy aims from the estimated lace. Everything
else about the system (gripper state, the scene) is exact: a robot knows its own arms. The noise of the
observation after move t comes from (variation.seed, t) alone, so an episode continued from a branch point
sees what it would have from reset. Without noise or drop the policy sees the simulator itself.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from lacectl.sim.system import Frame


def sensed(observation, system, variation, t: int):
    """(observation, system) as the policy sees them after `t` moves under `variation` (None: exact)."""
    if variation is None or not variation.changes_perception:
        return observation, system
    rng = np.random.default_rng([variation.seed, int(t)])
    true = observation.keypoints
    n = len(true)
    noise = rng.normal(0.0, variation.keypoint_noise, size=true.shape)
    visible = rng.uniform(size=n) >= variation.keypoint_drop
    estimate = true + noise
    if 0 < visible.sum() < n:
        u = system.geometry.keypoint_u
        estimate = np.column_stack([np.interp(u, u[visible], estimate[visible, k]) for k in range(3)])
    return dataclasses.replace(observation, keypoints=estimate), SensedSystem(system, estimate - true)


class SensedSystem:
    """The system as a policy sees it through the camera: `point_on_lace` carries the keypoint estimate's
    error (interpolated along the lace); every other attribute is the system's own."""

    def __init__(self, system, keypoint_error: np.ndarray):
        self._system, self.keypoint_error = system, keypoint_error

    def __getattr__(self, name):
        return getattr(self._system, name)

    def point_on_lace(self, lace: str, s: float) -> Frame:
        frame = self._system.point_on_lace(lace, s)
        g = self._system.geometry
        u = g.lace_length - s if lace == "left" else g.lace_length + g.connector_length + s
        error = [np.interp(u, g.keypoint_u, self.keypoint_error[:, k]) for k in range(3)]
        return Frame(frame.position + np.array(error), frame.rotation)
