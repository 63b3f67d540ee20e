"""TargetTracker and TrackingArbiter on scripted targets; the geometric measurement noise."""

import math

import numpy as np
import pytest

from asvrl.integration import TargetTracker, TrackingArbiter
from asvrl.integration.tracking import authors_detection_probability
from asvrl.perception import CameraModel, Detection
from asvrl.perception.projection import water_covariance

CAM = CameraModel()


def seen(tg_world, pose, t, rng=None, sigma_px=0.0, target=-1):
    """A detection of a world point as the camera gives it: project, perturb the pixel, back-project."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    dx, dy = tg_world[0] - pose[0], tg_world[1] - pose[1]
    body = np.array([[c * dx + s * dy, -s * dx + c * dy]])
    px, vis = CAM.project_np(body)
    assert vis[0]
    if sigma_px:
        px = px + rng.normal(0, sigma_px, px.shape)
    xy, ok = CAM.backproject_np(px)
    wx = pose[0] + c * xy[0, 0] - s * xy[0, 1]
    wy = pose[1] + s * xy[0, 0] + c * xy[0, 1]
    return Detection(pixel=tuple(px[0]), stamp=t, world=(wx, wy), target=target)


def test_water_covariance_matches_monte_carlo_and_grows_with_range():
    rng = np.random.default_rng(0)
    for d in (3.0, 6.0):
        px, _ = CAM.project_np(np.array([[d, 0.5]]))
        cov, ok = water_covariance(CAM, px, sigma_px=2.0)
        samples, okk = CAM.backproject_np(px + rng.normal(0, 2.0, (20000, 2)))
        emp = np.cov(samples[okk].T)
        np.testing.assert_allclose(cov[0], emp, rtol=0.08, atol=1e-5)
    # along the axis the std grows ~ d^2 (first order: dX/dv ~ d^2 / (f h) for a camera at height h)
    sd = [np.sqrt(water_covariance(CAM, CAM.project_np(np.array([[d, 0.0]]))[0], 10.0)[0][0, 0, 0]) for d in (2, 4, 8)]
    assert 3.0 < sd[1] / sd[0] < 5.0 and 3.0 < sd[2] / sd[1] < 5.0
    cov, ok = water_covariance(CAM, np.array([[600.0, 10.0]]), 1.0)  # above the horizon
    assert not ok[0] and np.isnan(cov[0]).all()


def test_two_drifting_targets_are_tracked_with_their_velocities():
    rng = np.random.default_rng(1)
    trk = TargetTracker(sigma_px=3.0, sigma_pitch_deg=0.0)
    v = np.array([[0.05, 0.02], [-0.03, 0.04]])
    p0 = np.array([[5.0, 1.0], [6.0, -1.0]])
    pose = (0.0, 0.0, 0.0)
    for k in range(120):  # 60 s at 2 Hz, the boat still
        t = 0.5 * k
        dets = [seen(p0[i] + v[i] * t, pose, t, rng, 3.0, target=i) for i in range(2)]
        trk.update(dets, pose)
        trk.age(t, pose)
    assert len(trk.tracks) == 2 and all(tr.confirmed for tr in trk.tracks)
    for tr in trk.tracks:
        i = tr.target
        np.testing.assert_allclose(tr.position(59.5), p0[i] + v[i] * 59.5, atol=0.15)
        np.testing.assert_allclose(tr.velocity, v[i], atol=0.02)


def test_tentative_confirmed_and_ageing_only_in_view():
    trk = TargetTracker(confirm_hits=2, max_misses=3.0, tentative_misses=1.5)
    pose = (0.0, 0.0, 0.0)
    trk.update([seen((4.0, 0.0), pose, 0.0)], pose)
    trk.age(0.0, pose)
    assert len(trk.tracks) == 1 and not trk.tracks[0].confirmed
    trk.update([seen((4.0, 0.0), pose, 0.5)], pose)
    assert trk.tracks[0].confirmed
    # turn away: the track is behind the camera and must not age, however long
    away = (0.0, 0.0, math.pi)
    for k in range(2, 200):
        trk.age(0.5 * k, away)
    assert len(trk.tracks) == 1 and trk.tracks[0].misses == 0.0
    # look at it again without seeing it: each image misses with p_D(4 m) of the authors' model
    p = float(authors_detection_probability(np.array([4.0]))[0])
    assert p == pytest.approx(1 - (1 / (1 + math.exp(-(0.4 * 4 - 3)))) ** 0.99)
    t, k = 99.5, 0  # the last ageing call was at 99.5 s
    while trk.tracks:
        k += 1
        trk.age(t + 0.5 * k, pose)
    assert k == math.ceil(3.0 / p)  # deleted at the first image where the expected misses reach 3
    assert trk.deleted[-1][2] == "unseen in view"


def test_an_associated_detection_resets_the_expected_misses():
    """A confirmed track that nearly aged out is seen again: its expected-miss count restarts at 0,
    so it survives as long as a fresh one (the count is of misses since the last hit)."""
    trk = TargetTracker(confirm_hits=2, max_misses=3.0)
    pose = (0.0, 0.0, 0.0)
    for t in (0.0, 0.5):
        trk.update([seen((4.0, 0.0), pose, t)], pose)
    trk.age(0.5, pose)
    p = float(authors_detection_probability(np.array([4.0]))[0])
    k = math.ceil(3.0 / p) - 1  # one image short of deletion
    for j in range(1, k + 1):
        trk.age(0.5 + 0.5 * j, pose)
    assert len(trk.tracks) == 1 and 1.5 < trk.tracks[0].misses < 3.0  # the first image is still in the pipeline
    t = 0.5 + 0.5 * k
    trk.update([seen((4.0, 0.0), pose, t + 0.1)], pose)
    assert trk.tracks[0].misses == 0.0
    trk.age(t + 0.5, pose)  # one image after the hit: a third of the way, not over the limit
    assert len(trk.tracks) == 1


def test_a_single_false_detection_never_confirms():
    trk = TargetTracker()
    pose = (0.0, 0.0, 0.0)
    trk.update([seen((3.0, 0.5), pose, 0.0)], pose)
    for k in range(1, 6):
        trk.age(0.5 * k, pose)
    assert trk.tracks == [] and trk.deleted[0][2] == "unseen in view"


def test_collection_deletes_tracks_in_the_net():
    trk = TargetTracker(collect_window=0.0)
    pose = (0.0, 0.0, 0.0)
    for t in (0.0, 0.5):
        trk.update([seen((3.0, 0.0), pose, t)], pose)
    assert trk.collect(0.5, (2.6, 0.0, 0.0), radius=0.3)  # 0.4 m ahead of the centre: in the net
    assert trk.tracks == []


def test_tracking_arbiter_remembers_a_target_out_of_view_and_resumes_the_tour_after():
    arb = TrackingArbiter(cover_range=None)
    arb.reset([(20.0, 0.0), (20.0, 10.0)], area=(0.0, -5.0, 30.0, 15.0))
    pose = (0.0, 0.0, 0.0)
    for t in (0.0, 0.5):
        g = arb.update(t, pose, [seen((4.0, 1.0), pose, t, target=3)])
    assert g.source == "track" and g.target == 3
    # turned away for 30 s (not in view, no detections): the goal stays the remembered target
    for k in range(60):
        g = arb.update(1.0 + 0.5 * k, (0.0, 0.0, math.pi))
    assert g.source == "track" and np.hypot(*(g.goal - (4.0, 1.0))) < 0.3
    g = arb.update(40.0, (3.9, 1.0, 0.0))  # over it: collected, back to the tour
    assert g.source == "waypoint" and tuple(g.goal) == (20.0, 0.0)


def test_tracking_arbiter_hysteresis_and_area():
    arb = TrackingArbiter(cover_range=None, hysteresis=0.7)
    arb.reset([(20.0, 0.0)], area=(0.0, -5.0, 30.0, 5.0))
    pose = (0.0, 0.0, 0.0)
    dets = lambda t: [seen((5.0, 0.3), pose, t, target=1), seen((5.3, -0.3), pose, t, target=2)]  # noqa: E731
    for t in (0.0, 0.5):
        g = arb.update(t, pose, dets(t))
    first = g.target
    # move so that the other one becomes slightly cheaper (< 1/0.7 of the current cost): no switch
    g = arb.update(1.0, (0.3, -0.1, 0.0), dets(1.0))
    assert g.target == first
    far = TrackingArbiter(cover_range=None, margin=1.0)
    far.reset([(20.0, 0.0)], area=(0.0, -5.0, 30.0, 0.5))
    for t in (0.0, 0.5):
        g = far.update(t, pose, [seen((6.0, 2.0), pose, t)])  # 1.5 m outside the area, margin 1 m
    assert g.source == "waypoint"


def test_bad_tracker_parameters_raise():
    with pytest.raises(ValueError, match="sigma_px"):
        TargetTracker(sigma_px=0.0)
    with pytest.raises(ValueError, match="confirm_hits"):
        TargetTracker(confirm_hits=0)
    with pytest.raises(ValueError, match="finite world"):
        TargetTracker().update([Detection(pixel=(1.0, 1.0), stamp=0.0, world=(np.nan, 0.0))], (0, 0, 0))
    with pytest.raises(ValueError, match="hysteresis"):
        TrackingArbiter(hysteresis=0.0)


def _second_detection_at(d2: float):
    """A track from one detection at t = 0, and a second detection (same pixel, so the same R)
    at t = 0.5 s placed at squared Mahalanobis distance ``d2`` from the track's prediction.

    By hand: the new track's position covariance is R and its velocity variance sigma_v^2 (no
    cross terms); over dt the constant-velocity prediction adds dt^2 sigma_v^2 and the discrete
    white-noise acceleration sigma_a^2 dt^4 / 4 to each position variance, so the innovation
    covariance is S = 2 R + (dt^2 sigma_v^2 + sigma_a^2 dt^4 / 4) I."""
    trk = TargetTracker()
    pose = (0.0, 0.0, 0.0)
    first = seen((3.0, 0.5), pose, 0.0)
    trk.update([first], pose)
    r = trk.measurement_covariance([first], pose)[0][0]
    dt = 0.5
    s = 2 * r + (dt**2 * 0.1**2 + 0.01**2 * dt**4 / 4) * np.eye(2)  # sigma_v = 0.1, sigma_a = 0.01 (defaults)
    offset = np.linalg.cholesky(s) @ np.array([math.sqrt(d2), 0.0])
    world = tuple(np.asarray(first.world) + offset)
    trk.update([Detection(pixel=first.pixel, stamp=dt, world=world)], pose)
    return trk


def test_association_gate_is_the_2_dof_99_percent_quantile():
    # chi-square with 2 dof: 99 % at 9.21; a 1-dof gate (6.63) would refuse d^2 = 8
    assert len(_second_detection_at(8.0).tracks) == 1
    assert len(_second_detection_at(9.0).tracks) == 1
    assert len(_second_detection_at(9.5).tracks) == 2


def test_a_tentative_track_at_3_m_is_deleted_at_its_second_expected_miss():
    trk = TargetTracker()
    pose = (0.0, 0.0, 0.0)
    trk.update([seen((3.0, 0.0), pose, 0.0)], pose)
    trk.age(0.0, pose)
    p = 1 - (1 / (1 + math.exp(-(0.4 * 3.0 - 3)))) ** 0.99  # p_D(3 m) = 0.856, the authors' miss model
    trk.age(0.5, pose)  # the next image: a detection could still be in the pipeline, no miss yet
    assert trk.tracks[0].misses == 0.0
    trk.age(1.0, pose)  # first expected miss
    assert len(trk.tracks) == 1 and trk.tracks[0].misses == pytest.approx(p)
    trk.age(1.5, pose)  # second: 2 p = 1.71 >= 1.5 (a tentative track's limit)
    assert not trk.tracks and trk.deleted[-1][2] == "unseen in view"


@pytest.mark.parametrize("kw", [{"floor": float("inf")}, {"floor": float("nan")}, {"sigma_pitch_deg": float("nan")}])
def test_a_non_finite_noise_floor_is_refused(kw):
    # before: one new track per detection (an infinite covariance gates nothing)
    with pytest.raises(ValueError, match=f"TargetTracker: {next(iter(kw))} must be finite"):
        TargetTracker(**kw)


def test_the_vectorised_filters_match_filterpy_track_by_track():
    """A second implementation: filterpy's KalmanFilter per track (its predict with
    Q_discrete_white_noise, its Joseph-form update) on the same detections, to 1e-12."""
    from filterpy.common import Q_discrete_white_noise
    from filterpy.kalman import KalmanFilter

    rng = np.random.default_rng(3)
    trk = TargetTracker(sigma_px=3.0)
    p0 = np.array([[4.0, 1.0], [7.0, -1.5], [9.0, 2.0]])
    v = np.array([[0.05, 0.0], [0.0, -0.04], [-0.02, 0.03]])
    pose = (0.0, 0.0, 0.1)
    ref: dict[int, KalmanFilter] = {}
    t_ref: dict[int, float] = {}
    for k in range(40):
        t = 0.5 * k
        idx = [i for i in range(3) if rng.random() < 0.8]  # some images miss some targets
        dets = [seen(p0[i] + v[i] * t, pose, t, rng, 3.0, target=i) for i in idx]
        if not dets:
            continue
        r, _ = trk.measurement_covariance(dets, pose)
        ids = trk.update(dets, pose)
        for tid in ref:  # every existing filter is predicted to the image's stamp
            dt = t - t_ref[tid]
            if dt > 0:
                ref[tid].F = np.array([[1.0, dt, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, dt], [0, 0, 0, 1.0]])
                ref[tid].Q = Q_discrete_white_noise(2, dt, 0.01**2, block_size=2)
                ref[tid].predict()
                t_ref[tid] = t
        for d, tid, rr in zip(dets, ids, r):
            if tid in ref:
                ref[tid].update(np.reshape(d.world, (2, 1)), R=rr)
            else:
                kf = KalmanFilter(dim_x=4, dim_z=2)
                kf.x = np.array([[d.world[0]], [0.0], [d.world[1]], [0.0]])
                kf.P = np.zeros((4, 4))
                kf.P[np.ix_([0, 2], [0, 2])] = rr
                kf.P[1, 1] = kf.P[3, 3] = 0.1**2
                kf.H = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])
                ref[tid], t_ref[tid] = kf, t
    assert len(trk.tracks) == 3
    for tr in trk.tracks:
        np.testing.assert_allclose(tr.x, ref[tr.id].x[:, 0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(tr.P, ref[tr.id].P, rtol=0, atol=1e-12)


def test_a_near_miss_revives_the_track_within_the_collection_window():
    pose = (0.0, 0.0, 0.0)
    for window in (0.0, 3.0):
        trk = TargetTracker(collect_window=window)
        for t in (0.0, 0.5):
            trk.update([seen((3.0, 0.0), pose, t, target=7)], pose)
        assert trk.collect(0.5, (3.0, 0.0, 0.0), radius=0.3) == [0]  # taken for collected
        assert trk.collect(0.6, (3.0, 0.0, 0.0), radius=0.3) == []  # once: its id is never reported twice
        assert trk.confirmed == []  # not offered to the arbiters meanwhile
        ids = trk.update([seen((3.0, 0.0), pose, 2.0, target=7)], pose)  # ... but seen again: a near miss
        # window 0: a new tentative track; otherwise the old one, confirmed again
        assert ids == ([1] if window == 0 else [0])
        assert [tr.confirmed for tr in trk.tracks] == [window > 0]
        assert trk.revived == (1 if window else 0)
        if window:  # revived: offered to the arbiters again, not left hidden
            assert [tr.id for tr in trk.confirmed] == [0] and math.isnan(trk.tracks[0].collected_at)
    trk = TargetTracker(collect_window=3.0)
    for t in (0.0, 0.5):
        trk.update([seen((3.0, 0.0), pose, t)], pose)
    trk.collect(0.5, (3.0, 0.0, 0.0), radius=0.3)
    trk.age(0.5, (0.0, 0.0, math.pi))
    trk.age(3.4, (0.0, 0.0, math.pi))
    assert len(trk.tracks) == 1
    trk.age(3.5, (0.0, 0.0, math.pi))  # the window is over: deleted as collected
    assert trk.tracks == [] and trk.deleted[-1][2] == "collected"
