"""The rheology reads the profiles files `bedload upscale` writes."""

import numpy as np
import pytest

from bedload.errors import BedloadError
from bedload.rheology import fits
from bedload.rheology.profiles import from_dataset, read_profiles
from bedload.upscaling import synthetic, upscale


def test_profiles_written_by_upscale_are_read(tmp_path):
    run = synthetic.hydrostatic_bed(tmp_path / "bed.h5", times=np.arange(540.0, 601.0, 5.0),
                                    layers=4)
    ds = upscale(run, hg=0.5, output=tmp_path / "p.h5")
    p = read_profiles(tmp_path / "p.h5")
    assert (p.re_p, p.theta, p.density_ratio, p.hg) == (
        ds.attrs["Re_p"], ds.attrs["theta"], ds.attrs["density_ratio"], 0.5)
    for name in ("phi", "K", "mu_eq_p", "eta_eq_f", "eta_eq_m", "J", "F"):
        np.testing.assert_array_equal(p.get(name), ds[name].values)
    assert p.get("static").dtype == bool
    np.testing.assert_array_equal(p.get("static"), ds["static"].values)
    np.testing.assert_array_equal(from_dataset(ds).get("near_wall"), ds["near_wall"].values)
    # a bed at rest has no moving layer: the fits say so instead of fitting
    with pytest.raises(BedloadError):
        fits.fit_phi_k(p)
