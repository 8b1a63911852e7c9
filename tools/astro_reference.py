#!/usr/bin/env python3
"""Reference table of source altitude and azimuth from astropy, for the Rust test
`server/control/tests/astropy_reference.rs`.

Converts (hour angle, declination) to (altitude, azimuth) with astropy's `HADec` and
`AltAz` frames for an observer at geodetic latitude 25 deg, longitude 0, height 0
(WGS84), pressure 0 (no refraction), and writes
`server/control/tests/data/hadec_altaz_astropy.csv`.

What the transformation does: astropy has no direct HADec -> AltAz transform; the
frame graph goes HADec -> ICRS -> AltAz through ERFA (`atoiq`/`aticq` one way,
`atciqz`/`atioq` back), so precession-nutation, Earth rotation, polar motion, annual
and diurnal aberration and light deflection are all applied once in each direction.
In ERFA the observed hour angle/declination and azimuth/elevation are related by a
pure rotation through the geodetic latitude (both are taken after polar motion and
diurnal aberration), so everything else cancels and the result is that rotation up
to the residual of the iterative inverses. The script checks this against astropy's
direct topocentric matrices (HADec -> topocentric ITRS -> AltAz, a pure rotation for
the same location and obstime) and refuses to write the table if the two differ by
more than MAX_PATH_RESIDUAL_DEG.

Usage: python3 tools/astro_reference.py   (from anywhere; needs `pip install astropy`)
"""

from pathlib import Path

import astropy
import astropy.units as u
import erfa
import numpy as np
from astropy.coordinates import ITRS, AltAz, EarthLocation, HADec
from astropy.time import Time
from astropy.utils import iers

# The obstime is arbitrary (the rotation does not depend on it); one inside the
# bundled IERS-B table keeps the run offline and repeatable.
iers.conf.auto_download = False
OBSTIME = Time("2010-01-01T00:00:00", scale="utc")
LATITUDE_DEG = 25.0
# Rows whose altitude is not above this are dropped (at or below the horizon).
MIN_ALTITUDE_DEG = 0.01
MAX_PATH_RESIDUAL_DEG = 1e-10

OUT = (
    Path(__file__).resolve().parent.parent
    / "server/control/tests/data/hadec_altaz_astropy.csv"
)


def cases():
    """(declination_deg, hour_angle_deg) pairs: the paper track, then wider cases."""
    rows = [(30.0, -8.0 + 0.5 * k) for k in range(33)]
    for dec in (-20.0, 0.0, 60.0, 89.0):
        for ha in (-150.0, -90.0, -30.0, 30.0, 90.0, 150.0):
            rows.append((dec, ha))
    return rows


def main():
    location = EarthLocation.from_geodetic(
        lon=0.0 * u.deg, lat=LATITUDE_DEG * u.deg, height=0.0 * u.m, ellipsoid="WGS84"
    )
    pairs = cases()
    dec = np.array([p[0] for p in pairs])
    ha = np.array([p[1] for p in pairs])
    hadec = HADec(
        ha=ha * u.deg,
        dec=dec * u.deg,
        obstime=OBSTIME,
        location=location,
        pressure=0.0 * u.hPa,
    )
    altaz_frame = AltAz(obstime=OBSTIME, location=location, pressure=0.0 * u.hPa)

    # The ordinary transformation (through ICRS) gives the table.
    altaz = hadec.transform_to(altaz_frame)
    # Astropy's direct rotation matrices, as a check that the above is a pure rotation.
    direct = hadec.transform_to(ITRS(obstime=OBSTIME, location=location)).transform_to(
        altaz_frame
    )
    alt = altaz.alt.deg
    az = altaz.az.wrap_at(360 * u.deg).deg
    d_alt = np.abs(alt - direct.alt.deg)
    d_az = np.abs((az - direct.az.deg + 180.0) % 360.0 - 180.0) * np.cos(
        np.radians(alt)
    )
    residual = max(d_alt.max(), d_az.max())
    print(f"ICRS path vs direct rotation: max {residual:.3g} deg")
    if residual > MAX_PATH_RESIDUAL_DEG:
        raise SystemExit("astropy's HADec -> AltAz is not a pure rotation here")

    keep = alt > MIN_ALTITUDE_DEG
    header = (
        f"# astropy {astropy.__version__} (pyerfa {erfa.__version__}, numpy {np.__version__}), "
        f"HADec -> AltAz, lat {LATITUDE_DEG} deg lon 0 height 0 WGS84, pressure 0, "
        f"obstime {OBSTIME.isot} UTC; regenerate with: python3 tools/astro_reference.py"
    )
    lines = [header, "declination_deg,hour_angle_deg,altitude_deg,azimuth_deg"]
    for k in np.flatnonzero(keep):
        # repr of a float round-trips exactly (17 significant digits at most).
        lines.append(
            f"{float(dec[k])!r},{float(ha[k])!r},{float(alt[k])!r},{float(az[k]) % 360.0!r}"
        )
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text("\n".join(lines) + "\n")
    print(
        f"wrote {keep.sum()} rows ({(~keep).sum()} below the horizon dropped) to {OUT}"
    )


if __name__ == "__main__":
    main()
