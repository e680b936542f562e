"""Home position and the local NED <-> WGS-84 projection (PX4's azimuthal equidistant)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from bridge.errors import SwerveError

EARTH_RADIUS = 6371000.0  # m, CONSTANTS_RADIUS_OF_EARTH


@dataclass(frozen=True)
class Home:
    """Geographic origin of the local NED frame (PX4 SITL's default: Zurich airfield)."""

    lat: float = 47.397742
    lon: float = 8.545594
    alt: float = 488.0  # m AMSL

    def to_global(self, north: float, east: float, down: float) -> tuple[float, float, float]:
        """(lat deg, lon deg, alt m AMSL) of a local NED point."""
        lat0, lon0 = math.radians(self.lat), math.radians(self.lon)
        x, y = north / EARTH_RADIUS, east / EARTH_RADIUS
        c = math.hypot(x, y)
        if not math.isfinite(c):  # a diverged state has no place on Earth
            return math.nan, math.nan, self.alt - down
        if c < 1e-15:
            return self.lat, self.lon, self.alt - down
        sin_c, cos_c = math.sin(c), math.cos(c)
        arg = cos_c * math.sin(lat0) + x * sin_c * math.cos(lat0) / c
        lat = math.asin(max(-1.0, min(1.0, arg)))
        lon = lon0 + math.atan2(y * sin_c, c * math.cos(lat0) * cos_c - x * math.sin(lat0) * sin_c)
        return math.degrees(lat), math.degrees(lon), self.alt - down

    def to_local(self, lat: float, lon: float, alt: float) -> tuple[float, float, float]:
        """Local NED (north, east, down) of a geographic point."""
        lat0, lon0 = math.radians(self.lat), math.radians(self.lon)
        la, lo = math.radians(lat), math.radians(lon)
        cos_d = math.cos(lo - lon0)
        arg = math.sin(lat0) * math.sin(la) + math.cos(lat0) * math.cos(la) * cos_d
        c = math.acos(max(-1.0, min(1.0, arg)))
        k = c / math.sin(c) if abs(c) > 1e-15 else 1.0
        north = k * (math.cos(lat0) * math.sin(la) - math.sin(lat0) * math.cos(la) * cos_d)
        east = k * math.cos(la) * math.sin(lo - lon0)
        return north * EARTH_RADIUS, east * EARTH_RADIUS, self.alt - alt


def parse_home(text: str) -> Home:
    """``LAT,LON,ALT`` (degrees, degrees, metres AMSL) from the command line."""
    parts = text.split(",")
    try:
        lat, lon, alt = (float(p) for p in parts)
    except ValueError:
        raise SwerveError(f"--home: expected LAT,LON,ALT, got {text!r}") from None
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0 and math.isfinite(alt)):
        raise SwerveError(f"--home: latitude/longitude out of range, got {text!r}")
    return Home(lat, lon, alt)
