"""Extraction against known polarization states and a plain NumPy reference."""

import numpy as np
import pytest

from asvrl.perception import polarimetric as pol

ANG = (0, 45, 90, 135)


def render_raw(s0, dolp, aolp, dtype=np.uint8):
    """Raw mosaic [2H, 2W] from per-pixel colour states (each [H, W, 3] BGR) at half resolution."""
    h, w, _ = s0.shape
    raw = np.zeros((2 * h, 2 * w), dtype=np.float64)
    for a in ANG:
        i = 0.5 * s0 * (1 + dolp * np.cos(2 * (np.radians(a) - aolp)))  # Malus / Stokes
        mosaic = np.zeros((h, w))
        mosaic[0::2, 0::2] = i[0::2, 0::2, 2]  # R
        mosaic[0::2, 1::2] = i[0::2, 1::2, 1]  # G
        mosaic[1::2, 0::2] = i[1::2, 0::2, 1]  # G
        mosaic[1::2, 1::2] = i[1::2, 1::2, 0]  # B
        r, c = pol.ANGLES[a]
        raw[r::2, c::2] = mosaic
    info = np.iinfo(dtype)
    return np.clip(np.round(raw), 0, info.max).astype(dtype)


def uniform_state(h=64, w=64, s0=(120.0, 160.0, 200.0), dolp=0.4, aolp=0.6):
    s0a = np.broadcast_to(np.array(s0), (h, w, 3)).copy()
    return s0a, np.full((h, w, 3), dolp), np.full((h, w, 3), aolp)


def test_split_angles_layout():
    raw = np.arange(16, dtype=np.uint8).reshape(4, 4)
    parts = pol.split_angles(raw)
    assert parts[90][0, 0] == raw[0, 0] and parts[45][0, 0] == raw[0, 1]
    assert parts[135][0, 0] == raw[1, 0] and parts[0][0, 0] == raw[1, 1]
    with pytest.raises(ValueError, match="divisible by 4"):
        pol.split_angles(np.zeros((6, 8), np.uint8))
    with pytest.raises(ValueError, match="uint8 or uint16"):
        pol.split_angles(np.zeros((8, 8), np.float32))


@pytest.mark.parametrize("dtype,scale", [(np.uint8, 1.0), (np.uint16, 16.0)])
def test_stokes_of_a_known_state(dtype, scale):
    s0, d, a = uniform_state(s0=(120.0 * scale, 160.0 * scale, 200.0 * scale))
    raw = render_raw(s0, d, a, dtype)
    S0, S1, S2 = pol.stokes(pol.angle_images(raw))
    inner = (slice(4, -4), slice(4, -4))
    np.testing.assert_allclose(S0[inner], s0[inner], atol=1.0 * scale)
    np.testing.assert_allclose(S1[inner], (s0 * d * np.cos(2 * a))[inner], atol=1.5 * scale)
    np.testing.assert_allclose(S2[inner], (s0 * d * np.sin(2 * a))[inner], atol=1.5 * scale)
    np.testing.assert_allclose(pol.dolp(S0, S1, S2)[inner], 0.4, atol=0.01)
    np.testing.assert_allclose(pol.aolp(S1, S2)[inner], 0.6, atol=0.01)
    expected_min = 0.5 * s0 * (1 - d)
    gs = pol.glare_suppressed(raw, "exact")
    assert gs.dtype == dtype and gs.shape == (64, 64, 3)
    np.testing.assert_allclose(gs[inner].astype(float), expected_min[inner], atol=1.0 * scale)
    # on a uniform state both modes agree exactly
    np.testing.assert_array_equal(pol.glare_suppressed(raw, "fast")[inner], gs[inner])


def numpy_reference_imin(raw):
    """Straightforward NumPy: bilinear RGGB demosaic by convolution, then the formulas."""
    def demosaic(m):
        h, w = m.shape
        out = np.zeros((h, w, 3))
        masks = {2: np.zeros((h, w)), 1: np.zeros((h, w)), 0: np.zeros((h, w))}
        masks[2][0::2, 0::2] = 1
        masks[1][0::2, 1::2] = 1
        masks[1][1::2, 0::2] = 1
        masks[0][1::2, 1::2] = 1
        k_rb = np.array([[0.25, 0.5, 0.25], [0.5, 1, 0.5], [0.25, 0.5, 0.25]])
        k_g = np.array([[0, 0.25, 0], [0.25, 1, 0.25], [0, 0.25, 0]])
        p = np.pad(m.astype(float), 1, mode="reflect")
        for ch, k in ((2, k_rb), (1, k_g), (0, k_rb)):
            pm = np.pad(masks[ch], 1, mode="reflect")
            acc = sum(k[i, j] * (p * pm)[i : i + h, j : j + w] for i in range(3) for j in range(3))
            out[..., ch] = acc
        return out

    imgs = {a: demosaic(m) for a, m in pol.split_angles(raw).items()}
    s0 = (imgs[0] + imgs[45] + imgs[90] + imgs[135]) / 2
    s1, s2 = imgs[0] - imgs[90], imgs[45] - imgs[135]
    return np.clip((s0 - np.sqrt(s1**2 + s2**2)) / 2, 0, 255)


def test_exact_mode_matches_numpy_reference_on_a_varying_scene():
    rng = np.random.default_rng(0)
    h = w = 48
    yy, xx = np.mgrid[0:h, 0:w]
    s0 = np.stack([80 + 60 * np.sin(xx / 7.0 + c) + 30 * np.cos(yy / 5.0) for c in range(3)], -1)
    d = np.clip(0.3 + 0.2 * np.sin(yy / 9.0), 0, 1)[..., None].repeat(3, -1)
    a = (0.5 + 0.4 * np.cos(xx / 11.0))[..., None].repeat(3, -1)
    raw = render_raw(np.clip(s0 + rng.normal(0, 2, s0.shape), 1, 250), d, a)
    ours = pol.glare_suppressed(raw, "exact").astype(float)
    ref = numpy_reference_imin(raw)
    inner = (slice(2, -2), slice(2, -2))
    # the only difference is rounding: the four debayered images are integers (as the sensor data)
    assert np.abs(ours[inner] - ref[inner]).max() <= 1.5
    assert np.abs(ours[inner] - ref[inner]).mean() < 0.5
    fast = pol.glare_suppressed(raw, "fast").astype(float)
    diff = np.abs(fast[inner] - ours[inner])
    assert diff.max() <= 12 and diff.mean() < 1.5  # the documented fast-mode difference


def test_negative_imin_is_clipped_not_wrapped():
    # a pixel with I0 >> I90 (noise beyond full polarization) makes I_min negative
    raw = np.zeros((8, 8), np.uint8)
    raw[1::2, 1::2] = 250  # I0 bright, everything else dark
    out = pol.glare_suppressed(raw, "exact")
    assert out.max() < 10  # a wrap-around would give values near 255


def test_empty_or_unsupported_mosaics_are_value_errors():
    import pytest

    from asvrl.perception import glare_suppressed

    with pytest.raises(ValueError, match="empty"):
        glare_suppressed(np.zeros((0, 8), np.uint8))
    with pytest.raises(ValueError, match="uint8 or uint16"):
        glare_suppressed(np.zeros((8, 8), np.float32))
