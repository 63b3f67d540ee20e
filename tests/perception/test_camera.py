import cv2
import numpy as np
import pytest
import torch

from asvrl.perception import CameraModel
from asvrl.perception.camera import pitched


@pytest.fixture
def cam():
    return CameraModel()


def _grid(cam, nu=40, nv=34):
    u, v = np.meshgrid(np.linspace(0, cam.width - 1, nu), np.linspace(0, cam.height - 1, nv))
    return np.stack((u.ravel(), v.ravel()), 1)


def test_camera_centre_matches_reference(cam):
    np.testing.assert_allclose(cam.center, [0.163, 0.002, 0.520], atol=1e-3)


def test_projection_equals_cv2(cam):
    rng = np.random.default_rng(0)
    pts = np.column_stack((rng.uniform(1, 15, 500), rng.uniform(-6, 6, 500), np.zeros(500)))
    px, vis = cam.project_np(pts)
    ref, _ = cv2.projectPoints(pts, np.array(cam.rvec), np.array(cam.tvec), cam.K, np.array(cam.dist))
    assert np.abs(px[vis] - ref[:, 0][vis]).max() < 1e-6
    assert vis.sum() > 100
    # the NumPy path and the torch path: the same pixels and the same visibility, 2-D points too
    pt, vt = cam.project(torch.from_numpy(pts))
    np.testing.assert_allclose(px, pt.numpy(), rtol=0, atol=1e-9)
    assert (vis == vt.numpy()).all()
    p2, v2 = cam.project_np(pts[:, :2])
    assert (p2 == px).all() and (v2 == vis).all()


def test_backprojection_agrees_with_cv2_undistort(cam):
    pix = _grid(cam)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-15)
    und = cv2.undistortPoints(pix.reshape(-1, 1, 2), cam.K, np.array(cam.dist), criteria=crit)[:, 0]
    xd = torch.tensor(np.column_stack(((pix[:, 0] - cam.cx) / cam.fx, (pix[:, 1] - cam.cy) / cam.fy)))
    ours = cam.undistort(xd).numpy()
    assert np.abs(ours - und).max() * cam.fx < 1e-6
    # and the water point agrees with the plane homography route
    xy, valid = cam.backproject_np(pix)
    hu = np.linalg.inv(cam.homography) @ np.column_stack((und * [cam.fx, cam.fy] + [cam.cx, cam.cy], np.ones(len(und)))).T
    np.testing.assert_allclose(xy[valid], (hu[:2] / hu[2]).T[valid], atol=1e-6)


def test_numpy_and_torch_backprojection_agree(cam):
    pix = _grid(cam)
    a, va = cam.backproject_np(pix)
    b, vb = cam.backproject(torch.from_numpy(pix))
    assert (va == vb.numpy()).all()
    assert np.abs(a[va] - b.numpy()[va]).max() < 1e-6


def test_round_trip_over_the_image(cam):
    pix = _grid(cam)
    xy, valid = cam.backproject_np(pix)
    assert valid.mean() > 0.8 and not valid.all()  # top rows look above the horizon
    back, vis = cam.project_np(np.column_stack((xy[valid], np.zeros(valid.sum()))))
    assert np.abs(back - pix[valid]).max() < 1e-6
    assert np.all(np.isfinite(xy[valid])) and np.all(np.isnan(xy[~valid]))  # above the horizon: NaN, valid=False
    # water -> pixel -> water
    pts = np.column_stack((np.linspace(1, 12, 50), np.linspace(-2, 2, 50)))
    px, vis = cam.project_np(pts)
    xy2, ok = cam.backproject_np(px)
    assert np.abs(xy2 - pts)[vis & ok].max() < 1e-6


def test_visibility_mask(cam):
    _, vis = cam.project_np(np.array([[-3.0, 0.0, 0.0], [5.0, 0.0, 0.0], [5.0, 30.0, 0.0]]))
    assert vis.tolist() == [False, True, False]


@pytest.mark.parametrize("rng_m,expected", [(2.0, 0.10), (6.0, 0.88), (9.0, 2.1)])
def test_ground_error_of_10px_matches_reference(cam, rng_m, expected):
    """Targets straight ahead at a range from the camera centre, shifted 10 px up the image."""
    x = cam.center[0] + rng_m
    px, _ = cam.project_np(np.array([[x, 0.0, 0.0]]))
    xy, _ = cam.backproject_np(px + [0.0, -10.0])
    assert np.linalg.norm(xy[0] - [x, 0.0]) == pytest.approx(expected, rel=0.05)


def test_yaml_round_trip(cam, tmp_path):
    cam.to_yaml(tmp_path / "ost.yaml", tmp_path / "pose.yaml")
    again = CameraModel.from_yaml(tmp_path / "ost.yaml", tmp_path / "pose.yaml")
    assert again == cam
    (tmp_path / "bad.yaml").write_text("foo: 1\n")
    with pytest.raises(ValueError, match="camera_info"):
        CameraModel.from_yaml(tmp_path / "bad.yaml")


def test_pure_pitch_moves_far_points_more(cam):
    bp = pitched(cam, np.radians(2.0), "pure")
    errs = []
    for d in (3.0, 6.0):
        px, _ = cam.project_np(np.array([[d, 0.0, 0.0]]))
        xy, _ = bp.backproject_np(px)
        errs.append(np.linalg.norm(xy[0] - [d, 0]))
    assert 0 < errs[0] < errs[1]
    assert 1.0 < errs[1] < 4.5  # the reference: 1.7-4.1 m at 6 m for 2 degrees


def test_pixels_above_the_horizon_or_outside_the_image_are_nan_and_invalid(cam):
    pix = np.array([[cam.cx, 5.0], [-3.0, cam.height - 10.0], [cam.width + 0.5, cam.height - 10.0],
                    [cam.cx, cam.height + 2.0], [cam.cx, cam.height - 10.0]])  # fmt: skip
    for xy, valid in (cam.backproject_np(pix), [t.numpy() for t in cam.backproject(torch.from_numpy(pix))]):
        assert valid.tolist() == [False, False, False, False, True]
        assert np.isnan(xy[:4]).all() and np.isfinite(xy[4]).all()


def _write_info(path, k=None, d=None, w=1224, h=1024):
    import yaml

    k = k if k is not None else [800.0, 0.0, 612.0, 0.0, 800.0, 512.0, 0.0, 0.0, 1.0]
    path.write_text(yaml.safe_dump({"image_width": w, "image_height": h, "camera_matrix": {"data": k},
                                    "distortion_coefficients": {"data": d if d is not None else [0.0] * 5}}))  # fmt: skip
    return path


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(k=[800.0, 0.0, 612.0, 0.0, 800.0, 512.0, 0.0, 0.0, 2.0]), "must be normalised"),
        (dict(k=[800.0, 0.0, 612.0, 0.0, float("nan"), 512.0, 0.0, 0.0, 1.0]), "must be finite"),
        (dict(d=[0.1, float("inf"), 0.0, 0.0, 0.0]), "must be finite"),
        (dict(w=1224.5), "image_width must be a positive whole number"),
        (dict(h=0), "image_height must be a positive whole number"),
    ],
)
def test_bad_camera_yaml_is_a_clear_error(tmp_path, kwargs, match):
    path = _write_info(tmp_path / "info.yaml", **kwargs)
    with pytest.raises(ValueError, match=match):
        CameraModel.from_yaml(path)


def test_camera_fields_are_checked():
    with pytest.raises(ValueError, match="rvec must be finite"):
        CameraModel(rvec=(0.0, float("nan"), 0.0))
    with pytest.raises(ValueError, match="width must be a whole number"):
        CameraModel(width=100.5)
