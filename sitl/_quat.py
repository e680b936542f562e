"""Jitted quaternion and vector helpers over plain floats (Hamilton, w x y z, body -> NED).

Small scalar functions on floats, returning tuples: no allocation in the per-step loops.
"""

from __future__ import annotations

import math

from sitl._jit import kernel


@kernel
def qmul(
    aw: float, ax: float, ay: float, az: float, bw: float, bx: float, by: float, bz: float
) -> tuple[float, float, float, float]:
    """The Hamilton product a * b."""
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


@kernel
def qnormalize(w: float, x: float, y: float, z: float) -> tuple[float, float, float, float]:
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return w / n, x / n, y / n, z / n


@kernel
def qcanonical(w: float, x: float, y: float, z: float) -> tuple[float, float, float, float]:
    """The same rotation with a non-negative scalar part (the short way round)."""
    if w < 0.0:
        return -w, -x, -y, -z
    return w, x, y, z


@kernel
def qrotate(
    w: float, x: float, y: float, z: float, vx: float, vy: float, vz: float
) -> tuple[float, float, float]:
    """v rotated by q (body vector -> world vector for an attitude quaternion)."""
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


@kernel
def qdcm_z(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """The body z axis in the world frame: the third column of the rotation matrix."""
    return 2.0 * (w * y + x * z), 2.0 * (y * z - w * x), w * w - x * x - y * y + z * z


@kernel
def qyaw(w: float, x: float, y: float, z: float) -> float:
    """Heading (ZYX Euler yaw) of the attitude, rad in (-pi, pi]."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


@kernel
def qfrom_two_vectors(
    sx: float, sy: float, sz: float, dx: float, dy: float, dz: float
) -> tuple[float, float, float, float]:
    """The shortest rotation taking direction s onto direction d (PX4's Quatf(src, dst))."""
    cx = sy * dz - sz * dy
    cy = sz * dx - sx * dz
    cz = sx * dy - sy * dx
    dot = sx * dx + sy * dy + sz * dz
    if math.sqrt(cx * cx + cy * cy + cz * cz) < 1e-5 and dot < 0.0:
        ax, ay, az = abs(sx), abs(sy), abs(sz)
        if ax < ay:
            px, py, pz = (1.0, 0.0, 0.0) if ax < az else (0.0, 0.0, 1.0)
        else:
            px, py, pz = (0.0, 1.0, 0.0) if ay < az else (0.0, 0.0, 1.0)
        return qnormalize(0.0, sy * pz - sz * py, sz * px - sx * pz, sx * py - sy * px)
    n = math.sqrt((sx * sx + sy * sy + sz * sz) * (dx * dx + dy * dy + dz * dz))
    return qnormalize(dot + n, cx, cy, cz)


@kernel
def qfrom_axes(
    xx: float,
    xy: float,
    xz: float,
    yx: float,
    yy: float,
    yz: float,
    zx: float,
    zy: float,
    zz: float,
) -> tuple[float, float, float, float]:
    """The quaternion of the rotation matrix whose columns are the body x, y, z axes."""
    r00, r01, r02 = xx, yx, zx
    r10, r11, r12 = xy, yy, zy
    r20, r21, r22 = xz, yz, zz
    tr = r00 + r11 + r22
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        return qnormalize(0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s)
    if r00 > r11 and r00 > r22:
        s = math.sqrt(1.0 + r00 - r11 - r22) * 2.0
        return qnormalize((r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s)
    if r11 > r22:
        s = math.sqrt(1.0 + r11 - r00 - r22) * 2.0
        return qnormalize((r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s)
    s = math.sqrt(1.0 + r22 - r00 - r11) * 2.0
    return qnormalize((r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s)


@kernel
def wrap_pi(a: float) -> float:
    """The angle in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@kernel
def clamp(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else (hi if v > hi else v)
