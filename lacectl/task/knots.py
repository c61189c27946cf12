"""Knot topology of a lace from 3-D polylines: linking, writhe, knot invariants, tie checks.

The one module to import them from; they live in ``lacectl.task.curves`` (curve geometry),
``lacectl.task.invariants`` (Gauss codes and knot invariants) and ``lacectl.task.ties`` (the tie checks).

Everything here works on plain ``(n, 3)`` numpy arrays of points (a polyline), so it
applies to any backend's keypoints, to hand-built curves and to recorded data alike.
Definitions, conventions and calibration are in ``docs/knots.md``. In short:

* The whole lace is one open curve: left tip ... left anchor, the connector through the
  shoe, right anchor ... right tip (lacectl's 55 keypoints already run this way, the
  connector's middle at index 27 = ``len // 2``).
* ``linking_number`` / ``writhe``: the Gauss double integral between polylines, summed
  exactly segment pair by segment pair (the signed solid angle of Klenin & Langowski
  2000); no projection is chosen.
* ``close_curve``: an open curve is closed by carrying each end radially out from the
  curve's centroid to a far sphere (10x its radius) and joining the two far points along
  a great circle. One deterministic closure; the far arc cannot add entanglement.
* ``gauss_code`` of the closed curve in a random generic projection (seeded, redrawn if
  a crossing is nearly degenerate), and from it ``determinant`` (|Alexander(-1)|),
  ``vassiliev_v2`` (Casson) and ``vassiliev_v3`` via Polyak-Viro Gauss-diagram formulas;
  ``knot_invariants`` is the one entry point.
* ``check_first_throw`` and ``check_bow``: the verdicts a shoe-tying search is judged by.

Crossing signs are right-handed positive; the right trefoil has v3 = +1, v2 = 1, det 3.
"""
from __future__ import annotations

from lacectl.task.curves import (close_curve, closest_approach, is_closed, lace_halves, linking_number, resample,
                                 whole_lace, writhe)
from lacectl.task.invariants import (GaussCode, KnotInvariants, determinant, gauss_code, knot_invariants,
                                     vassiliev_v2, vassiliev_v3)
from lacectl.task.ties import (FIRST_THROW_LINK, BowCheck, FirstThrowCheck, Loop, check_bow, check_first_throw, cut_at,
                               find_loops, unslip)

__all__ = [
    "FIRST_THROW_LINK", "BowCheck", "FirstThrowCheck", "GaussCode", "KnotInvariants", "Loop",
    "check_bow", "check_first_throw", "close_curve", "closest_approach", "cut_at", "determinant",
    "find_loops", "gauss_code", "is_closed", "knot_invariants", "lace_halves", "linking_number",
    "resample", "unslip", "vassiliev_v2", "vassiliev_v3", "whole_lace", "writhe",
]
