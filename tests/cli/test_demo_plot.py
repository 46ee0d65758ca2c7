"""The demo's plot draws each series where its data maps, with round ticks, or fails plainly."""

from __future__ import annotations

import math
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

pytest.importorskip("PIL")

from PIL import Image  # noqa: E402

from armature.cli._demo_plot import SIZE, draw, payload  # noqa: E402
from armature.cli._raster import COLOURS, nice_ticks, tick_labels  # noqa: E402


def _out(dof: int = 6) -> dict:
    t = np.linspace(0.0, 4.0, 2000)
    # separate bands, so that no joint's line covers another's
    q = 0.5 * np.arange(dof) + 0.15 * np.sin(3.0 * t[:, None] + np.arange(dof))
    poses = np.c_[0.6 + 0.2 * np.sin(t), 0.1 * np.cos(t), 0.2 + 0.1 * t]
    goal = np.eye(4)
    goal[:3, 3] = poses[-1] + [0.03, 0.0, 0.0]
    robot = SimpleNamespace(name="puma560", joint_names=[f"j{i}" for i in range(dof)])
    return {"log": SimpleNamespace(t=t, q=q), "poses": poses, "goal": goal, "robot": robot}


def _near(img: np.ndarray, u: float, v: float, colour: str, r: int = 2) -> bool:
    """Whether a pixel within ``r`` of (u, v) has ``colour`` (within antialiasing)."""
    rgb = np.array([int(colour[i : i + 2], 16) for i in (1, 3, 5)], float)
    c, w = round(u), round(v)
    patch = img[w - r : w + r + 1, c - r : c + r + 1, :3].astype(float)
    return bool(np.min(np.abs(patch - rgb).max(axis=-1)) < 40)


@pytest.mark.parametrize("dof", [6, 7])
def test_every_series_and_marker_is_drawn_where_its_data_maps(tmp_path, dof):
    out = _out(dof)
    data = payload(out, str(tmp_path / "demo.png"))
    axes = draw(data)
    img = np.asarray(Image.open(tmp_path / "demo.png").convert("RGB"))
    assert img.shape == (SIZE[1], SIZE[0], 3)
    t, q = out["log"].t, out["log"].q
    for j in range(dof):
        u, v = axes["joints"].px(t[::97], q[::97, j])
        for a, b in zip(u, v, strict=True):
            assert _near(img, a, b, COLOURS[j]), (j, a, b)
        # and not where another joint's band is
        u, v = axes["joints"].px(t[::97], q[::97, j] + 0.25)
        assert not any(_near(img, a, b, COLOURS[j], r=0) for a, b in zip(u, v, strict=True))
    P, g = out["poses"], out["goal"][:3, 3]
    for name, (i, k) in (("top", (0, 1)), ("side", (0, 2))):
        ax = axes[name]
        u, v = ax.px(P[::50, i], P[::50, k])
        inside = [_near(img, a, b, "#1f77b4") or _near(img, a, b, "#2ca02c")
                  for a, b in zip(u, v, strict=True)]  # fmt: skip
        assert all(inside), name
        assert _near(img, *ax.px(g[i], g[k]), "#d62728", r=1), name
        assert _near(img, *ax.px(P[0, i], P[0, k]), "#2ca02c", r=1), name
        # one metre is as many pixels on both axes (an undistorted view)
        (u0, u1), (v0, v1) = ax.px([0.0, 1.0], [0.0, 1.0])
        assert math.isclose(u1 - u0, v0 - v1, rel_tol=1e-9)


def test_without_pillow_the_plot_is_an_import_error_and_no_file(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "PIL", None)  # import PIL raises ImportError
    with pytest.raises(ImportError):
        draw(payload(_out(), str(tmp_path / "x.png")))
    assert not (tmp_path / "x.png").exists()


@settings(max_examples=200, deadline=None)
@example(128.0, -6.75, 4)  # found by CI: a step of 5e-8 on ticks near 128
@given(
    st.floats(-1e6, 1e6, allow_nan=False),
    st.floats(-9.0, 6.0),
    st.integers(3, 9),
)
def test_ticks_are_round_evenly_spaced_and_fill_the_range(lo, log_span, most):
    hi = lo + 10.0**log_span
    if not hi - lo > 1e-9 * max(1.0, abs(lo)):  # below float resolution at lo
        return
    ticks = nice_ticks(lo, hi, most)
    assert 2 <= len(ticks) <= most
    step = ticks[1] - ticks[0]
    eps = 1e-9 * step + 1e-12 * max(abs(lo), abs(hi))
    assert ticks[0] >= lo - eps and ticks[-1] <= hi + eps
    # no round value left out at either end
    assert ticks[0] - step < lo + eps and ticks[-1] + step > hi - eps
    np.testing.assert_allclose(np.diff(ticks), step, rtol=1e-9, atol=eps)
    mag = 10.0 ** math.floor(math.log10(step) + 1e-9)
    m = min((1.0, 2.0, 2.5, 5.0, 10.0), key=lambda m: abs(step / mag - m))
    # a tick far from 0 holds the step only to its own rounding (128 + 5e-8: 3e-14 of
    # 5e-8, and the difference of two such ticks doubles it)
    tol = 1e-6 + 8 * np.finfo(float).eps * max(abs(lo), abs(hi)) / step
    assert abs(step / mag - m) < tol
    nice = m * mag  # each tick a whole multiple of the round step
    assert np.all(np.abs(ticks / nice - np.round(ticks / nice)) < tol)
    labels = tick_labels(ticks)
    assert len(set(labels)) == len(labels)
    np.testing.assert_allclose([float(s) for s in labels], ticks, rtol=0, atol=1e-6 * step)


def test_warming_up_the_raster_changes_nothing_it_draws(tmp_path):
    import io

    from armature.cli import _raster

    data = payload(_out(), "")
    first = io.BytesIO()
    draw(data, first)
    _raster.warm()
    again = io.BytesIO()
    draw(data, again)
    assert first.getvalue() == again.getvalue()
