"""The shipped altimetry files: present, unchanged (SHA-256 of their README), what they hold."""

from __future__ import annotations

import hashlib
import re

import numpy as np
import pytest

from auvsim.resources import models_dir

FOLDER = models_dir() / "currents" / "med_2005"


def _readme_digests() -> dict[str, str]:
    text = (FOLDER / "README.md").read_text()
    return dict(re.findall(r"\| `([^`]+\.nc)` \| `([0-9a-f]{64})` \|", text))


def test_every_file_matches_its_readme_digest_and_the_licence_is_stated():
    digests = _readme_digests()
    assert len(digests) == 4
    for name, digest in digests.items():
        assert hashlib.sha256((FOLDER / name).read_bytes()).hexdigest() == digest, name
    text = (FOLDER / "README.md").read_text()
    assert "Copernicus Marine" in text and "licence" in text.lower()


def test_the_med_record_is_91_daily_adt_maps():
    xr = pytest.importorskip("xarray")
    with xr.open_dataset(FOLDER / "dt_med_allsat_phy_l4_2005T2.nc") as ds:
        assert ds.adt.shape == (91, 128, 344)
        days = np.diff(ds.time.values) / np.timedelta64(1, "D")
        assert np.all(days == 1.0)
        assert str(ds.time.values[0])[:10] == "2005-04-01"
        assert ds.adt.attrs["units"] == "m"
