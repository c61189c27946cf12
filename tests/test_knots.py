"""Knot topology from 3-D polylines (lacectl.task.knots) on hand-built curves with known answers.

Every topological answer is checked under 20 random rotations with noise of 1e-3 of the
curve's size (fixed seeds): it must never change. First-throw calibration (docs/knots.md):
|linking integral| between the laces is 0.00-0.04 untouched, 0.42-0.51 crossed once, 0.86-0.98
wrapped once and 1.76-1.94 wrapped twice, so the threshold 0.75 sits midway between one
crossing and one full wrap.
"""

import numpy as np
import pytest

import knot_curves as kc
from lacectl.errors import ConfigError
from lacectl.task import knots as K
from lacectl.task.invariants import _v3_by_triples

SHOE_TOP = np.array([0.0, 0.0, 0.6])


def rotation(seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def moved(curve, seed, noise=1e-3):
    """The curve rotated at random and jittered by `noise` of its size (still closed if it was)."""
    c = np.asarray(curve, dtype=float)
    size = np.linalg.norm(c.max(axis=0) - c.min(axis=0))
    out = c @ rotation(seed).T + np.random.default_rng(1000 + seed).normal(scale=noise * size, size=c.shape)
    if K.is_closed(c):
        out[-1] = out[0]
    return out


def key(curve, seed=0):
    return K.knot_invariants(curve, seed).key


# ----------------------------------------------------------------------------- the whole lace
def test_whole_lace_runs_tip_shoe_tip_and_halves_invert_it():
    left, right = kc.two_laces(1.0)
    w = K.whole_lace(left, right)
    assert w.shape == (55, 3)                                   # like lacectl's 55 keypoints
    assert np.allclose(w[0], left[-1]) and np.allclose(w[-1], right[-1])
    assert np.allclose(w[27], 0.5 * (left[0] + right[0]))       # the connector's middle
    a, b = K.lace_halves(w)
    assert np.allclose(a, np.vstack([w[27], left])) and np.allclose(b, np.vstack([w[27], right]))
    conn = np.linspace(left[0], right[0], 7)[1:-1]
    w2 = K.whole_lace(left, right, conn)
    assert len(w2) == 27 + 27 + 5 and np.allclose(w2[27:32], conn)


def test_resample_bounds_segments_and_keeps_the_polyline():
    c = kc.trefoil(1, 30)
    r = K.resample(c, 0.1)
    seg = np.linalg.norm(np.diff(r, axis=0), axis=1)
    assert seg.max() <= 0.1 + 1e-12 and len(r) > 5 * len(c)
    assert np.isclose(seg.sum(), np.linalg.norm(np.diff(c, axis=0), axis=1).sum())
    assert all(np.isclose(np.linalg.norm(r - p, axis=1).min(), 0) for p in c)   # old points kept
    # the Gauss integral is exact per segment, so subdividing does not change it
    assert np.isclose(K.writhe(r), K.writhe(c), atol=1e-9)
    assert key(r) == key(c) == (3, 1, 1)


# ----------------------------------------------------------------------------- Gauss integrals
def _quadrature(a, b):
    """Midpoint-rule Gauss integral of fine polylines (1/4pi sum (ra - rb) . (dra x drb) / |ra - rb|^3)."""
    ma, mb = 0.5 * (a[1:] + a[:-1]), 0.5 * (b[1:] + b[:-1])
    da, db = np.diff(a, axis=0), np.diff(b, axis=0)
    r = ma[:, None] - mb[None]
    return float((np.einsum("ijk,ijk->ij", r, np.cross(da[:, None], db[None]))
                  / np.linalg.norm(r, axis=2) ** 3).sum() / (4 * np.pi))


def test_linking_integral_matches_the_double_integral_and_its_sign():
    ring_a, ring_b = kc.hopf_link(400)
    assert np.isclose(K.linking_number(ring_a, ring_b), _quadrature(ring_a, ring_b), atol=1e-3)
    a = np.array([[-1, 0, 0], [0, 0.1, 0.1], [1, 0, 0]])
    b = np.array([[0, -1, 0.5], [0.1, 0, 0.6], [0, 1, 0.4]])
    exact = K.linking_number(a, b)
    assert abs(exact) > 0.05
    assert np.isclose(exact, _quadrature(K.resample(a, 2e-3), K.resample(b, 2e-3)), atol=2e-3)
    assert np.isclose(K.linking_number(b, a), exact) and np.isclose(K.linking_number(a[::-1], b), -exact)


@pytest.mark.parametrize("apart, expected", [(1.0, 1), (3.0, 0), (2.5, 0)])
def test_linking_of_closed_rings_is_an_integer_under_rotations(apart, expected):
    a, b = kc.hopf_link(60, apart)
    for s in range(20):
        R = rotation(s)
        lk = K.linking_number(a @ R.T, b @ R.T)
        assert abs(lk - round(lk)) < 1e-9 and abs(round(lk)) == expected
    if expected:
        lk = K.linking_number(a, b)
        assert np.isclose(K.linking_number(a, b[::-1]), -lk)                 # reversing one ring
        assert np.isclose(K.linking_number(a * [1, 1, -1], b * [1, 1, -1]), -lk)   # mirror


def test_writhe_is_zero_when_flat_odd_under_mirror_and_the_mean_projected_writhe():
    assert K.writhe(kc.circle()) == 0.0 and K.writhe(kc.curly_unknot() * [1, 1, 0]) == 0.0
    t = kc.trefoil(1, 100)
    w = K.writhe(t)
    assert 3.0 < w < 4.0
    assert np.isclose(K.writhe(t * [1, 1, -1]), -w) and np.isclose(K.writhe(t @ rotation(3).T), w)
    # the writhe of a closed curve is its crossings' sign sum averaged over all directions
    mean = np.mean([K.gauss_code(t, seed=s).sign.sum() for s in range(400)])
    assert abs(mean - w) < 0.2


# ----------------------------------------------------------------------------- closure
def test_close_curve_goes_out_radially_to_ten_radii():
    arc = kc.long_knot(kc.trefoil(1))
    c = K.close_curve(arc)
    assert np.array_equal(c[0], c[-1]) and np.array_equal(c[:len(arc)], arc)
    seg = np.linalg.norm(np.diff(arc, axis=0), axis=1)
    centre = (seg[:, None] * 0.5 * (arc[1:] + arc[:-1])).sum(0) / seg.sum()
    radius = np.linalg.norm(arc - centre, axis=1).max()
    far = c[len(arc):-1]
    assert np.allclose(np.linalg.norm(far - centre, axis=1), 10 * radius)
    d0 = (arc[0] - centre) / np.linalg.norm(arc[0] - centre)
    assert np.allclose((far[-1] - centre) / (10 * radius), d0)          # the left end's ray
    closed = kc.trefoil(-1)
    assert np.array_equal(K.close_curve(closed), closed)
    assert key(np.c_[np.linspace(0, 1, 9), np.zeros(9), np.zeros(9)]) == (1, 0, 0)


# ----------------------------------------------------------------------------- invariants
KNOWN = {
    "circle": (kc.circle, (1, 0, 0)),
    "curly unknot": (kc.curly_unknot, (1, 0, 0)),
    "right trefoil": (lambda: kc.trefoil(1), (3, 1, 1)),
    "left trefoil": (lambda: kc.trefoil(-1), (3, 1, -1)),
    "figure-eight": (kc.figure_eight, (5, -1, 0)),
    "cinquefoil T(2,5)": (lambda: kc.torus_knot(2, 5), (5, 3, 5)),
    "open right trefoil": (lambda: kc.long_knot(kc.trefoil(1)), (3, 1, 1)),
    "open left trefoil": (lambda: kc.long_knot(kc.trefoil(-1)), (3, 1, -1)),
    "open figure-eight": (lambda: kc.long_knot(kc.figure_eight()), (5, -1, 0)),
    "square (open)": (kc.square_knot, (9, 2, 0)),
    "square (closed)": (lambda: kc.square_knot(open_curve=False), (9, 2, 0)),
    "granny right": (kc.granny_knot, (9, 2, 2)),
    "granny left": (lambda: kc.granny_knot(-1), (9, 2, -2)),
    "slipped overhand": (lambda: kc.slipped(kc.long_knot(kc.trefoil(1)), 3), (1, 0, 0)),
}


@pytest.mark.parametrize("name", KNOWN)
def test_known_knots_never_change_under_rotation_and_noise(name):
    build, expected = KNOWN[name]
    curve = build()
    assert key(curve) == expected
    for s in range(20):
        assert key(moved(curve, s), seed=s) == expected, (name, s)


def test_the_curly_unknot_has_many_crossings_from_above():
    code = K.gauss_code(kc.curly_unknot(), direction=(0, 0, 1))
    assert len(code) >= 6 and key(kc.curly_unknot()) == (1, 0, 0)
    assert len(code.without_kinks()) < len(code)                    # its Reidemeister-I curls


def test_names_and_the_sign_convention():
    right = K.knot_invariants(kc.trefoil(1))
    assert right.name == "right trefoil" and K.gauss_code(kc.trefoil(1)).sign.tolist() == [1, 1, 1]
    assert K.knot_invariants(kc.torus_knot(2, 3)).name == "right trefoil"
    assert K.knot_invariants(kc.square_knot()).name == "square"
    assert K.knot_invariants(kc.granny_knot(-1)).name == "granny"
    assert K.knot_invariants(kc.torus_knot(3, 4)).name == "unknown"            # 8_19: (3, 5, 10)
    assert K.knot_invariants(kc.torus_knot(3, 4)).key == (3, 5, 10)


def test_v3_matrix_formula_equals_the_sum_over_triples():
    rng = np.random.default_rng(7)
    n_checked = 0
    for _ in range(25):
        walk = np.cumsum(rng.normal(size=(35, 3)), axis=0)
        for seed in range(3):
            code = K.gauss_code(walk, seed)
            assert K.vassiliev_v3(code) == _v3_by_triples(code)
            n_checked += len(code.without_kinks()) >= 3
    assert n_checked > 40


def test_random_knots_agree_across_projections():
    rng = np.random.default_rng(11)
    seen = set()
    for _ in range(30):
        walk = np.cumsum(rng.normal(size=(60, 3)), axis=0)
        keys = {key(walk, s) for s in range(6)}
        assert len(keys) == 1
        seen |= keys
    assert len(seen) >= 2                   # not all of them unknots


def test_deterministic_for_a_seed():
    c = kc.long_knot(kc.figure_eight())
    a, b = K.gauss_code(c, seed=5), K.gauss_code(c, seed=5)
    assert str(a) == str(b) and np.array_equal(a.direction, b.direction)
    assert not np.array_equal(a.direction, K.gauss_code(c, seed=6).direction)


# ----------------------------------------------------------------------------- first throw
CALIBRATION = [   # (turns, lowest |Lk|, highest |Lk|, passes)
    (0.0, 0.0, 0.05, False),      # untouched, hanging apart
    (0.5, 0.40, 0.55, False),     # crossed once
    (1.0, 0.80, 1.05, True),      # wrapped once: the first throw
    (2.0, 1.70, 2.05, True),      # wrapped twice
]
VARIANTS = [{}, {"drop": 0.0}, {"lean": 0.3}, {"rise": 0.3}, {"reach": 0.1}, {"radius": 0.04}]


@pytest.mark.parametrize("turns, lo, hi, passes", CALIBRATION)
def test_first_throw_calibration(turns, lo, hi, passes):
    for hand in (1, -1):
        for kw in VARIANTS:
            lace = K.whole_lace(*kc.two_laces(hand * turns, **kw))
            check = K.check_first_throw(lace, SHOE_TOP, 0.15)
            assert lo <= abs(check.linking) <= hi, (turns, kw, check.linking)
            assert bool(check) is passes and (check.reason == "") is passes
            if turns:
                assert np.sign(check.linking) == hand
            assert (K.FIRST_THROW_LINK > abs(check.linking)) is not passes
    lace = K.whole_lace(*kc.two_laces(turns))
    for s in range(20):
        R = rotation(s)
        check = K.check_first_throw(moved(lace, s, noise=1e-4), R @ SHOE_TOP, 0.15)
        assert bool(check) is passes


def test_a_first_throw_is_the_unknot_as_a_whole_its_tails_hanging_or_not():
    """A first throw winds the laces round each other, it does not knot the lace: closed as a whole (the connector
    under it) it is the unknot, whether the tails hang down beside the shoe or run out, either hand, so a bow whose
    loops slip out leaves the unknot, as check_bow asks."""
    for turns in (0.5, 1.0, -1.0, 2.0):
        for kw in VARIANTS:
            assert K.knot_invariants(K.whole_lace(*kc.two_laces(turns, **kw))).key == (1, 0, 0), (turns, kw)


def test_first_throw_must_be_near_the_shoe_top():
    far = K.whole_lace(*kc.two_laces(1.0, lift=0.5))
    check = K.check_first_throw(far, SHOE_TOP, 0.15)
    assert abs(check.linking) > K.FIRST_THROW_LINK and not check
    assert check.distance > 0.45 and "from the shoe top" in check.reason
    assert K.check_first_throw(far, SHOE_TOP + [0, 0, 0.55], 0.15)
    weak = K.check_first_throw(K.whole_lace(*kc.two_laces(0.5)), SHOE_TOP, 0.15)
    assert "linking integral is +0.4" in weak.reason


# ----------------------------------------------------------------------------- slipped knots, bows
def test_slipped_overhand_is_a_trefoil_once_its_loop_is_cut():
    standing = kc.long_knot(kc.trefoil(1))
    slip = kc.slipped(standing, 3)
    tip = len(standing) - 1
    centre = np.array([standing[:, 0].mean(), standing[:, 1].max() - 3.5, 0.0])
    left, right, tails = K.find_loops(slip, centre, 4.0, shoe_index=1)
    assert not left and right[0].tip == tip and right[0].length > 10 and tails[0] > 5
    for s in range(20):
        moved_slip = moved(slip, s)
        assert key(moved_slip, s) == (1, 0, 0)
        assert key(K.cut_at(moved_slip, [tip], keep=0), s) == (3, 1, 1)


@pytest.mark.parametrize("handed, knot, ok", [((1, -1), "square", True), ((-1, 1), "square", True),
                                              ((1, 1), "granny", False), ((-1, -1), "granny", False)])
def test_bow_square_passes_granny_is_named(handed, knot, ok):
    curve, shoe, centre, radius = kc.bow(handed)
    for s in range(20):
        c = curve if s == 0 else moved(curve, s)
        R = np.eye(3) if s == 0 else rotation(s)
        check = K.check_bow(c, R @ centre, radius, shoe_index=shoe, seed=s)
        assert bool(check) is ok and check.knot == knot, (s, check.reason)
        assert check.whole.key == (1, 0, 0)
        assert check.unslipped.v3 == (0 if ok else 2 * handed[0])
        assert [lp.tip < shoe for lp in check.loops] == [True, False]
        assert min(lp.length for lp in check.loops) > 8 and min(check.tail_lengths) > 3
    if not ok:
        assert "granny" in check.reason


def test_bow_failures_say_why():
    curve, shoe, centre, radius = kc.bow()
    assert "loop reaches" in K.check_bow(curve, centre, radius, shoe, min_loop_length=20).reason
    assert "tail is" in K.check_bow(curve, centre, radius, shoe, min_tail_length=10).reason
    assert "0 loop(s) left" in K.check_bow(curve, centre, 30.0, shoe).reason      # core swallows all
    square = kc.square_knot()
    not_slipped = K.check_bow(square, [square[:, 0].mean(), 0, 0], 8.0)
    assert not not_slipped and "not the unknot" in not_slipped.reason and "square" in not_slipped.reason
    untied = K.check_bow(K.whole_lace(*kc.two_laces(0.0)), SHOE_TOP, 0.1)
    assert not untied and "loop(s)" in untied.reason
    assert untied.whole.key == (1, 0, 0)


def test_cut_at_keeps_the_piece_with_the_shoe():
    c = np.c_[np.arange(10.0), np.zeros(10), np.zeros(10)]
    assert np.array_equal(K.cut_at(c, [7, 2], keep=4), c[2:8])
    assert np.array_equal(K.cut_at(c, [7], keep=9), c[7:])
    with pytest.raises(ConfigError, match="itself a cut"):
        K.cut_at(c, [4], keep=4)


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("bad, words", [
    (np.zeros((5, 2)), "expected an (n, 3) array"),
    (np.zeros(6), "expected an (n, 3) array"),
    (np.zeros((2, 3, 3)), "expected an (n, 3) array"),
    ([[0, 0, 0]], "at least 2 points"),
    ([[0, 0, 0], [1, np.nan, 0], [2, 0, 0]], "point 1 is not finite"),
    ([[0, 0, 0], [1, 0, np.inf]], "point 1 is not finite"),
    ([[0, 0, 0], [1, 0]], "not an array of numbers"),
    ("abc", "not an array of numbers"),
])
def test_bad_curves_are_named(bad, words):
    for f in (K.knot_invariants, K.writhe, K.close_curve, lambda c: K.linking_number(c, np.eye(3))):
        with pytest.raises(ConfigError, match=words.replace("(", r"\(").replace(")", r"\)")):
            f(bad)
    assert issubclass(ConfigError, ValueError)


def test_bad_parameters_are_named():
    lace = K.whole_lace(*kc.two_laces(1.0))
    with pytest.raises(ConfigError, match="max_segment"):
        K.resample(lace, 0.0)
    with pytest.raises(ConfigError, match="near_point"):
        K.check_first_throw(lace, (0, 0), 0.1)
    with pytest.raises(ConfigError, match="max_distance"):
        K.check_first_throw(lace, SHOE_TOP, -1)
    with pytest.raises(ConfigError, match="shoe_index"):
        K.check_first_throw(lace, SHOE_TOP, 0.1, shoe_index=54)
    with pytest.raises(ConfigError, match="core_radius"):
        K.check_bow(lace, SHOE_TOP, float("nan"))
    with pytest.raises(ConfigError, match="core_center"):
        K.find_loops(lace, [0, np.nan, 0], 0.1)
    with pytest.raises(ConfigError, match="far"):
        K.close_curve(lace, far=0.5)
    with pytest.raises(ConfigError, match="direction"):
        K.gauss_code(lace, direction=(0, 0, 0))
    with pytest.raises(ConfigError, match="coincide|distinct"):
        K.knot_invariants(np.ones((5, 3)))


def test_a_curve_through_itself_is_refused():
    t = np.linspace(0, 2 * np.pi, 81)
    lemniscate = np.c_[np.sin(t), np.sin(t) * np.cos(t), np.zeros_like(t)]   # crosses itself at 0
    lemniscate[-1] = lemniscate[0]
    with pytest.raises(ConfigError, match="passes through itself"):
        K.knot_invariants(lemniscate)
