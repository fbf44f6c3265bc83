"""Per-ray shading of a view (numba): projector coordinates, radiometry, defocus terms.

For every camera ray with its first hit (distance ``s``, unit normal facing the camera,
albedo, specular lobe) this computes in one pass:

* the surface point ``X = s d`` and its projector-frame coordinates ``Xp = R X + T``;
* the projector pixel ``(u_p, v_p)``: the pinhole projection with OpenCV distortion, the
  same formula as :meth:`slgui.core.lens.Lens.project` (eqs 38-44);
* whether the point is inside the DMD image and faces the projector;
* the irradiance weight (before the shadow test): a DLP pixel emits equal flux, so
  ``E = (Z_ref / Z_p)^2 cos(theta_i) / cos(alpha)`` (uniform on a plane perpendicular to
  the projector axis), seen as ``albedo E + lobe`` with the energy-normalised Blinn-Phong
  lobe ``ks (m + 8) / 8 (n.h)^m E``, times natural vignetting ``cos^4(beta)``;
* the defocus terms of camera and projector (signed distance along the ray to each
  nominal focal plane and its rate per mm of focus offset, see ``optics.FocusModel``)
  and the pixels-per-mm scales at the point.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .kernels import numba_threads

__all__ = ["shade_rays"]

NAN = np.nan


@njit(parallel=True, cache=True)
def _shade(d, s, nrm, albedo, spec, shin, R, T, kp, dp, wp, hp, cp, zref, vign,
           nc, distc, npj, distp, fxc,
           X, XP, UV, INFOV, COSI, W, AMB, CD0, CK, PD0, PK, CSC, PSC, LD, DIST):
    k1, k2, p1, p2, k3 = dp[0], dp[1], dp[2], dp[3], dp[4]
    fx, fy, cx, cy, sk = kp[0], kp[1], kp[2], kp[3], kp[4]
    for i in prange(d.shape[0]):
        si = s[i]
        INFOV[i] = False
        COSI[i] = 0.0
        W[i] = 0.0
        AMB[i] = 0.0
        if not math.isfinite(si):
            for c in range(3):
                X[i, c] = NAN
                XP[i, c] = NAN
                LD[i, c] = 0.0
            UV[i, 0] = NAN
            UV[i, 1] = NAN
            CD0[i] = NAN
            CK[i] = 0.0
            PD0[i] = NAN
            PK[i] = 0.0
            CSC[i] = NAN
            PSC[i] = NAN
            DIST[i] = 0.0
            continue
        x0 = si * d[i, 0]
        x1 = si * d[i, 1]
        x2 = si * d[i, 2]
        X[i, 0] = x0
        X[i, 1] = x1
        X[i, 2] = x2
        q0 = R[0, 0] * x0 + R[0, 1] * x1 + R[0, 2] * x2 + T[0]
        q1 = R[1, 0] * x0 + R[1, 1] * x1 + R[1, 2] * x2 + T[1]
        q2 = R[2, 0] * x0 + R[2, 1] * x1 + R[2, 2] * x2 + T[2]
        XP[i, 0] = q0
        XP[i, 1] = q1
        XP[i, 2] = q2
        if q2 > 0:
            xn = q0 / q2
            yn = q1 / q2
            r2 = xn * xn + yn * yn
            radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
            xd = xn * radial + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn)
            yd = yn * radial + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn
            u = fx * xd + sk * yd + cx
            v = fy * yd + cy
        else:
            u = NAN
            v = NAN
        UV[i, 0] = u
        UV[i, 1] = v
        # direction and distance to the projector centre
        l0 = cp[0] - x0
        l1 = cp[1] - x1
        l2 = cp[2] - x2
        dist = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
        l0 /= dist
        l1 /= dist
        l2 /= dist
        LD[i, 0] = l0
        LD[i, 1] = l1
        LD[i, 2] = l2
        DIST[i] = dist
        n0, n1, n2 = nrm[i, 0], nrm[i, 1], nrm[i, 2]
        ci = n0 * l0 + n1 * l1 + n2 * l2
        COSI[i] = ci
        inside = (q2 > 0 and u >= -0.5 and u <= wp - 0.5 and v >= -0.5 and v <= hp - 0.5)
        INFOV[i] = inside
        vg = d[i, 2] ** 4 if vign else 1.0
        AMB[i] = albedo[i] * vg
        if inside and ci > 0:
            rp = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
            e = (zref / q2) ** 2 * ci / (q2 / rp)
            w = albedo[i] * e
            if spec[i] > 0:
                h0 = l0 - d[i, 0]
                h1 = l1 - d[i, 1]
                h2 = l2 - d[i, 2]
                hn = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
                nh = (n0 * h0 + n1 * h1 + n2 * h2) / hn
                if nh > 0:
                    m = shin[i]
                    w += spec[i] * (m + 8.0) / 8.0 * nh ** m * e
            W[i] = w * vg
        # defocus terms: camera (camera frame), projector (projector frame)
        rc = si
        cosr = (x0 * nc[0] + x1 * nc[1] + x2 * nc[2]) / rc
        CD0[i] = (x0 * nc[0] + x1 * nc[1] + x2 * nc[2] - distc * nc[2]) / cosr
        CK[i] = nc[2] / cosr
        rpj = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
        cosp = (q0 * npj[0] + q1 * npj[1] + q2 * npj[2]) / rpj
        PD0[i] = (q0 * npj[0] + q1 * npj[1] + q2 * npj[2] - distp * npj[2]) / cosp
        PK[i] = npj[2] / cosp
        CSC[i] = fxc / x2
        PSC[i] = fx / q2 if q2 > 0 else NAN


def shade_rays(twin, d, s, nrm, albedo, spec, shin) -> dict:
    """Run the shading kernel for rays ``d`` (unit, camera frame) with first hits ``s``."""
    rig = twin.rig
    n = len(d)
    prj = rig.projector
    out = {k: np.empty((n, 3)) for k in ("X", "Xp", "ldir")}
    out["uv"] = np.empty((n, 2))
    out["in_fov"] = np.empty(n, np.bool_)
    for k in ("cos_i", "w", "amb", "cd0", "ck", "pd0", "pk", "cscale", "pscale", "dist"):
        out[k] = np.empty(n)
    kp = np.array([prj.fx, prj.fy, prj.cx, prj.cy, prj.skew])
    with numba_threads(8 * n):
        _shade(np.ascontiguousarray(d), s, np.ascontiguousarray(nrm), albedo, spec, shin,
               rig.R, rig.T, kp, prj.dist, float(prj.width), float(prj.height),
               rig.projector_center, float(twin.proj_ref_depth), bool(twin.vignetting),
               np.asarray(twin.camera_focus.normal), float(twin.camera_focus.distance),
               np.asarray(twin.projector_focus.normal), float(twin.projector_focus.distance),
               float(rig.camera.fx),
               out["X"], out["Xp"], out["uv"], out["in_fov"], out["cos_i"], out["w"], out["amb"],
               out["cd0"], out["ck"], out["pd0"], out["pk"], out["cscale"], out["pscale"],
               out["ldir"], out["dist"])
    return out
