"""Volume fraction, number density and phase averages against closed forms (eqs. 11–17).

Expected values are written here from their definitions (scipy quadrature of the sphere
cross-section against the normalised Gaussian), not with the package's kernels.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import erf

from bedload.upscaling import upscale
from bedload.upscaling.synthetic import write_run

LX, LY, LZ, NY = 4.0, 20.0, 4.0, 200
SCALES = {"rho_f": 1.0, "eta_f": 1.0, "density_ratio": 2.5, "d": 1.0,
          "g": np.array([0.0, -1.0, 0.0]), "shear_rate": 1.0}


def norm(y, hg):
    """∫_0^Ly exp(-((y - s)/hg)^2) ds."""
    return 0.5 * hg * math.sqrt(math.pi) * (erf(y / hg) + erf((LY - y) / hg))


def expected_phi(y, heights, diameters, hg):
    total = 0.0
    for yp, dp in zip(heights, diameters, strict=False):
        r = 0.5 * dp
        lo, hi = max(-r, -yp), min(r, LY - yp)
        def f(s, r=r, yp=yp):
            return math.pi * (r * r - s * s) * math.exp(-(((y - yp - s) / hg) ** 2))
        total += quad(f, lo, hi, epsabs=1e-14, epsrel=1e-12)[0]
    return total / (LX * LZ * norm(y, hg))


def particles_run(path, heights, diameters, mobile, velocity=None, moment=None):
    n = len(heights)
    pos = np.zeros((2, n, 3))
    pos[:, :, 0] = np.linspace(0.5, 3.5, n)
    pos[:, :, 1] = heights
    pos[:, :, 2] = 2.0
    vel = np.zeros((2, n, 3)) if velocity is None else np.broadcast_to(velocity, (2, n, 3))
    mom = np.zeros((2, n, 3, 3)) if moment is None else np.broadcast_to(moment, (2, n, 3, 3))
    return write_run(path, scales=SCALES, box=(LX, LY, LZ), ny=NY, times=np.array([0.0, 1.0]),
                     diameter=np.asarray(diameters), mobile=np.asarray(mobile),
                     particles={"position": pos, "velocity": vel, "contact_moment": mom})


HEIGHTS = [0.0, 3.0, 3.0, 7.3, 19.8]
DIAMETERS = [1.0, 0.9, 1.05, 1.1, 1.0]
MOBILE = [False, True, True, True, True]


@pytest.mark.parametrize("hg", [1.0, 0.5, 0.1])
def test_phi_is_the_gaussian_convolution_of_sphere_sections(tmp_path, hg):
    # a fixed half-grain at y = 0 (only its upper half is in the box), grains on two planes,
    # and one cut by the top wall
    path = particles_run(tmp_path / "run.h5", HEIGHTS, DIAMETERS, MOBILE)
    ds = upscale(path, hg=hg, window=(0.0, 1.0))
    y = ds.y.values
    picks = np.linspace(0, len(y) - 1, 41).astype(int)
    want = np.array([expected_phi(y[j], HEIGHTS, DIAMETERS, hg) for j in picks])
    np.testing.assert_allclose(ds.phi.values[picks], want, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("hg", [1.0, 0.25])
def test_n_counts_mobile_grains_exactly(tmp_path, hg):
    path = particles_run(tmp_path / "run.h5", HEIGHTS, DIAMETERS, MOBILE)
    ds = upscale(path, hg=hg, window=(0.0, 1.0))
    y = ds.y.values
    want = sum(np.exp(-(((y - yp) / hg) ** 2)) for yp, m in zip(HEIGHTS, MOBILE, strict=False) if m)
    want = want / (LX * LZ * np.array([norm(v, hg) for v in y]))
    np.testing.assert_allclose(ds.n.values, want, rtol=1e-12)


def test_particle_average_and_kinetic_stress_of_two_grains(tmp_path):
    # two grains on one plane: ⟨u⟩^p is their mean, ⟨u'u'⟩^p their population covariance
    u = np.array([[1.0, 0.2, 0.0], [3.0, -0.2, 0.5]])
    path = particles_run(tmp_path / "run.h5", [5.0, 5.0], [1.0, 1.0], [True, True], velocity=u)
    ds = upscale(path, hg=1.0, window=(0.0, 1.0))
    near = np.abs(ds.y.values - 5.0) < 1.5
    np.testing.assert_allclose(ds.u_p.values[near], 2.0, rtol=1e-12)
    np.testing.assert_allclose(ds.u_p_y.values[near], 0.0, atol=1e-12)
    cov_xx, cov_xy = 1.0, 0.5 * (-1.0 * 0.2 + 1.0 * -0.2)  # (u1x−ū)(u1y−v̄) averaged
    rho_p = 2.5
    np.testing.assert_allclose(ds.Sigma_p_xx_kinetic.values[near],
                               -rho_p * ds.phi.values[near] * cov_xx, rtol=1e-10)
    np.testing.assert_allclose(ds.Sigma_p_xy_kinetic.values[near],
                               -rho_p * ds.phi.values[near] * cov_xy, rtol=1e-10)
    # the granular flux: Σ V_p u_px / (L_x L_z)
    assert ds.attrs["q_mean"] == pytest.approx(math.pi / 6 * 4.0 / (LX * LZ), rel=1e-12)


def test_a_grain_alone_in_one_snapshot_keeps_the_kinetic_stress_finite(tmp_path):
    # one grain high above the others in one snapshot only: at its height the other snapshot
    # has no grain, and the time-averaged kinetic stress must stay finite (no NaN leak)
    pos = np.zeros((2, 2, 3))
    pos[:, 0, 1] = 5.0
    pos[:, 1, 1] = [5.0, 12.0]
    vel = np.zeros((2, 2, 3))
    vel[1, 1, 0] = 1.0
    path = write_run(tmp_path / "run.h5", scales=SCALES, box=(LX, LY, LZ), ny=NY,
                     times=np.array([0.0, 1.0]), diameter=np.ones(2), mobile=np.ones(2),
                     particles={"position": pos, "velocity": vel,
                                "contact_moment": np.zeros((2, 2, 3, 3))})
    ds = upscale(path, hg=1.0, window=(0.0, 1.0))
    near = np.abs(ds.y.values - 12.0) < 2.0
    assert np.isfinite(ds.Sigma_p_xx_kinetic.values).all()
    assert np.isfinite(ds.u_p.values[near]).all()


def test_plane_weights_of_stretched_cells_integrate_the_gaussian_over_each_cell():
    """With the faces of a grid stretched in y, each weight is G integrated over its own cell
    (checked against a fine midpoint quadrature), rows sum to 1, and faces of equal cells give
    the uniform weights."""
    from bedload.upscaling.kernels import plane_weights

    uniform_faces = np.linspace(0.0, 4.0, 41)
    centres = 0.5 * (uniform_faces[1:] + uniform_faces[:-1])
    y = np.array([0.05, 1.0, 2.37, 3.9])
    np.testing.assert_allclose(plane_weights(y, centres, 0.3, uniform_faces),
                               plane_weights(y, centres, 0.3), rtol=0, atol=1e-14)
    heights = 0.1 * 1.15 ** np.clip(np.arange(30) - 10, 0, None)
    faces = np.concatenate([[0.0], np.cumsum(heights)])
    centres = 0.5 * (faces[1:] + faces[:-1])
    y = np.array([0.3, 1.1, 2.5, faces[-1] - 0.2])
    hg = 0.4
    weights = plane_weights(y, centres, hg, faces)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, rtol=0, atol=1e-13)
    fine = []
    for lo, hi in zip(faces[:-1], faces[1:], strict=True):
        s = lo + (np.arange(2000) + 0.5) * (hi - lo) / 2000
        fine.append(np.exp(-((y[:, None] - s[None, :]) / hg) ** 2).sum(axis=1) * (hi - lo) / 2000)
    fine = np.array(fine).T
    np.testing.assert_allclose(weights, fine / fine.sum(axis=1, keepdims=True), rtol=0, atol=1e-8)
