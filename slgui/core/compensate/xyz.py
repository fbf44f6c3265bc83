"""Overall (X, Y, Z) error compensation from a reference volume (thesis 4.5, eqs. 23-26).

A circle grid moved by the stage gives reference points with known world coordinates
``(X, Y, Z)`` and their structured-light measurements ``(X_s, Y_s, Z_s)``:

* eq. 23 -- the rigid world -> sensor transform (rotation ``[u v w]``, translation ``T``),
  here the least-squares (Kabsch) fit over all reference points, or given;
* eq. 24 -- each reference point's error vector ``eps = measured - true`` in the sensor
  frame, stored in a look-up table keyed by the *measured* position (the only position
  known when a new measurement is corrected);
* eqs. 25-26 -- the thesis' correction ``s(v) = sum_i w_i(v) eps_i`` over the ``k = 8``
  nearest reference points with inverse-square-distance weights
  ``w_i = |v - v_i|^-2 / sum_p |v - v_p|^-2`` (``method="idw"``);
* ``method="tps"`` -- a smooth alternative: a thin-plate spline (``scipy``'s
  ``RBFInterpolator``, optional smoothing) over all reference points, baked onto a regular
  grid and applied by trilinear interpolation. Unlike the 8-nearest weighting it does
  not jump where the neighbour set changes.

The corrected point is ``v - s(v)``. Points outside the reference volume (its measured
bounding box plus ``margin_mm``) are refused by default: the table says nothing there.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import RBFInterpolator, RegularGridInterpolator
from scipy.spatial import cKDTree

__all__ = ["rigid_transform", "error_vectors", "XYZCompensation", "build_xyz_compensation",
           "axis_improvement", "FORMAT"]

FORMAT = "slgui-xyz-compensation"
_MIN_POINTS = {"idw": 8, "tps": 10}


def _pts(a, what: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{what} must have shape (N, 3), got {a.shape}")
    return a


def rigid_transform(world, sensor) -> tuple[np.ndarray, np.ndarray, float]:
    """Eq. 23: least-squares rotation ``R`` and translation ``T`` with ``sensor ~ R world + T``.

    Returns ``(R, T, rms)``; the rows of ``R`` are the thesis' ``u, v, w`` axes. Needs at
    least three non-collinear points.
    """
    A = _pts(world, "world points")
    B = _pts(sensor, "sensor points")
    if A.shape != B.shape:
        raise ValueError(f"world ({len(A)}) and sensor ({len(B)}) point counts differ")
    ok = np.isfinite(A).all(1) & np.isfinite(B).all(1)
    A, B = A[ok], B[ok]
    if len(A) < 3:
        raise ValueError(f"rigid transform needs at least 3 finite point pairs, got {len(A)}")
    ca, cb = A.mean(0), B.mean(0)
    H = (A - ca).T @ (B - cb)
    U, S, Vt = np.linalg.svd(H)
    if S[1] < 1e-9 * max(S[0], 1e-300):
        raise ValueError("rigid transform: reference points are collinear")
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    T = cb - R @ ca
    rms = float(np.sqrt(np.mean(np.sum((A @ R.T + T - B) ** 2, axis=1))))
    return R, T, rms


def error_vectors(world, measured, R=None, T=None) -> np.ndarray:
    """Eq. 24: ``measured - (R world + T)`` per reference point (sensor frame)."""
    A = _pts(world, "world points")
    B = _pts(measured, "measured points")
    if A.shape != B.shape:
        raise ValueError(f"world ({len(A)}) and measured ({len(B)}) point counts differ")
    R = np.eye(3) if R is None else np.asarray(R, float)
    T = np.zeros(3) if T is None else np.asarray(T, float)
    return B - (A @ R.T + T)


@dataclass(eq=False)
class XYZCompensation:
    """The error look-up table and how to interpolate it."""

    measured: np.ndarray            # (N, 3) reference points as measured (sensor frame)
    errors: np.ndarray              # (N, 3) eq. 24 error vectors
    method: str = "idw"             # "idw" (eqs. 25-26) or "tps"
    k: int = 8                      # idw: neighbours
    smoothing: float = 0.0          # tps: RBFInterpolator smoothing
    grid_step_mm: float | None = None  # tps: baked grid spacing (default: extent / 24)
    margin_mm: float = 0.0          # allowed distance outside the reference bounding box
    outside: str = "raise"          # pipeline policy for points outside: raise|keep|nan
    R: np.ndarray = field(default_factory=lambda: np.eye(3))   # eq. 23, for reporting
    T: np.ndarray = field(default_factory=lambda: np.zeros(3))
    transform_rms: float = 0.0

    def __post_init__(self):
        self.measured = _pts(self.measured, "reference points")
        self.errors = _pts(self.errors, "error vectors")
        if self.measured.shape != self.errors.shape:
            raise ValueError("reference points and error vectors differ in count")
        ok = np.isfinite(self.measured).all(1) & np.isfinite(self.errors).all(1)
        self.measured, self.errors = self.measured[ok], self.errors[ok]
        if self.outside not in ("raise", "keep", "nan"):
            raise ValueError(f"outside must be 'raise', 'keep' or 'nan', got {self.outside!r}")
        if self.method not in _MIN_POINTS:
            raise ValueError(f"unknown compensation method {self.method!r} (use idw or tps)")
        if self.method == "idw" and not 1 <= int(self.k):
            raise ValueError(f"idw needs k >= 1 neighbours, got {self.k}")
        need = max(_MIN_POINTS[self.method], int(self.k) if self.method == "idw" else 0)
        if len(self.measured) < need:
            raise ValueError(f"too few reference points for {self.method}: {len(self.measured)} "
                             f"(need at least {need})")
        c = self.measured - self.measured.mean(0)
        sv = np.linalg.svd(c, compute_uv=False)
        if sv[2] < 0.02 * sv[0]:                 # thickness under 2 % of the extent
            raise ValueError("reference points do not span a volume (all on one plane): "
                             "measure the grid at several stage positions")
        self.lo = self.measured.min(0)
        self.hi = self.measured.max(0)
        self._tree = None
        self._grid = None

    # -- evaluation ---------------------------------------------------------------------
    def inside(self, points) -> np.ndarray:
        P = np.asarray(points, dtype=np.float64)
        tol = self.margin_mm + 1e-6 * float(np.max(self.hi - self.lo))
        return np.all((P >= self.lo - tol) & (P <= self.hi + tol), axis=-1)

    def _idw(self, P: np.ndarray) -> np.ndarray:
        if self._tree is None:
            self._tree = cKDTree(self.measured)
        k = min(int(self.k), len(self.measured))
        d, idx = self._tree.query(P, k=k)
        if k == 1:
            d, idx = d[:, None], idx[:, None]
        exact = d[:, 0] < 1e-9
        w = 1.0 / np.maximum(d, 1e-9) ** 2                          # eq. 25
        w /= w.sum(axis=1, keepdims=True)
        s = np.einsum("nk,nkc->nc", w, self.errors[idx])            # eq. 26
        s[exact] = self.errors[idx[exact, 0]]
        return s

    def _tps_grid(self):
        if self._grid is None:
            ext = self.hi - self.lo
            step = self.grid_step_mm or float(np.max(ext)) / 24.0
            pad = self.margin_mm + step
            axes = [np.arange(self.lo[i] - pad, self.hi[i] + pad + step, step)
                    for i in range(3)]
            # scale to the unit box so the spline is not dominated by the long axis
            scale = np.maximum(ext, 1e-9)
            rbf = RBFInterpolator((self.measured - self.lo) / scale, self.errors,
                                  kernel="thin_plate_spline", smoothing=self.smoothing,
                                  degree=1)
            G = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
            vals = rbf((G - self.lo) / scale).reshape(*(len(a) for a in axes), 3)
            self._grid = RegularGridInterpolator(axes, vals, method="linear",
                                                 bounds_error=False, fill_value=None)
        return self._grid

    def correction(self, points) -> np.ndarray:
        """``s(v)`` for points ``(..., 3)`` (NaN rows give NaN)."""
        P = np.asarray(points, dtype=np.float64)
        flat = P.reshape(-1, 3)
        out = np.full_like(flat, np.nan)
        ok = np.isfinite(flat).all(1)
        if ok.any():
            out[ok] = self._idw(flat[ok]) if self.method == "idw" else self._tps_grid()(flat[ok])
        return out.reshape(P.shape)

    def apply(self, points, outside: str = "raise") -> np.ndarray:
        """Corrected points ``v - s(v)``, same shape (float64).

        ``outside``: ``"raise"`` (default) refuses points outside the reference volume,
        ``"keep"`` leaves them uncorrected, ``"nan"`` blanks them.
        """
        if outside not in ("raise", "keep", "nan"):
            raise ValueError(f"outside must be 'raise', 'keep' or 'nan', got {outside!r}")
        P = np.asarray(points, dtype=np.float64)
        if P.shape[-1] != 3:
            raise ValueError(f"points must have shape (..., 3), got {P.shape}")
        fin = np.isfinite(P).all(-1)
        ins = self.inside(P) & fin
        out_n = int((fin & ~ins).sum())
        if out_n and outside == "raise":
            box = " x ".join(f"[{a:.1f}, {b:.1f}]" for a, b in zip(self.lo, self.hi))
            raise ValueError(f"reference volume does not cover the measurement: {out_n} of "
                             f"{int(fin.sum())} points lie outside {box} mm")
        res = P.copy()
        if ins.any():
            res[ins] = P[ins] - self.correction(P[ins])
        if outside == "nan":
            res[fin & ~ins] = np.nan
        return res

    def apply_pointmap(self, pm, outside: str | None = None):
        """A corrected copy of a ``PointMap``; ``outside`` defaults to the table's policy."""
        from dataclasses import replace

        pts = self.apply(np.where(pm.valid[..., None], pm.points, np.nan),
                         outside=outside or self.outside)
        valid = pm.valid & np.isfinite(pts).all(-1)
        pts = pts.astype(np.float32)
        pts[~valid] = np.nan
        return replace(pm, points=pts, valid=valid)

    def apply_points(self, pm, corr=None, rig=None):
        """Pipeline hook (``slgui.core.pipeline.reconstruct``): the corrected point map."""
        return self.apply_pointmap(pm)

    # -- serialisation ------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"format": FORMAT, "version": 1, "method": self.method, "k": int(self.k),
                "smoothing": float(self.smoothing), "grid_step_mm": self.grid_step_mm,
                "margin_mm": float(self.margin_mm), "outside": self.outside,
                "transform": {"R": self.R.tolist(), "T": self.T.tolist(),
                              "rms_mm": self.transform_rms},
                "measured": np.round(self.measured, 6).tolist(),
                "errors": np.round(self.errors, 7).tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> "XYZCompensation":
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise ValueError(f"not an xyz compensation table (format must be {FORMAT!r})")
        try:
            tr = d.get("transform", {})
            return cls(measured=d["measured"], errors=d["errors"], method=d["method"],
                       k=int(d.get("k", 8)), smoothing=float(d.get("smoothing", 0.0)),
                       grid_step_mm=d.get("grid_step_mm"),
                       margin_mm=float(d.get("margin_mm", 0.0)),
                       outside=d.get("outside", "raise"),
                       R=np.asarray(tr.get("R", np.eye(3)), float),
                       T=np.asarray(tr.get("T", np.zeros(3)), float),
                       transform_rms=float(tr.get("rms_mm", 0.0)))
        except KeyError as e:
            raise ValueError(f"xyz compensation table: missing key {e.args[0]!r}") from None


def build_xyz_compensation(world, measured, method: str = "idw", k: int = 8,
                           smoothing: float = 0.0, transform=None, margin_mm: float = 0.0,
                           grid_step_mm: float | None = None,
                           outside: str = "raise") -> XYZCompensation:
    """Reference look-up table from world and measured reference points (eqs. 23-24).

    ``transform``: ``(R, T)`` world -> sensor if known (e.g. the stage is aligned to the
    sensor); by default it is fitted (eq. 23). Rows with a NaN are dropped.
    """
    A = _pts(world, "world points")
    B = _pts(measured, "measured points")
    if A.shape != B.shape:
        raise ValueError(f"world ({len(A)}) and measured ({len(B)}) point counts differ")
    ok = np.isfinite(A).all(1) & np.isfinite(B).all(1)
    A, B = A[ok], B[ok]
    if len(A) < _MIN_POINTS.get(method, 8):
        raise ValueError(f"too few reference points: {len(A)} valid (need at least "
                         f"{max(_MIN_POINTS.get(method, 8), k if method == 'idw' else 0)})")
    if transform is None:
        R, T, rms = rigid_transform(A, B)
    else:
        R, T = (np.asarray(x, float) for x in transform)
        rms = float(np.sqrt(np.mean(np.sum((A @ R.T + T - B) ** 2, axis=1))))
    eps = error_vectors(A, B, R, T)
    return XYZCompensation(measured=B, errors=eps, method=method, k=k, smoothing=smoothing,
                           grid_step_mm=grid_step_mm, margin_mm=margin_mm, outside=outside,
                           R=R, T=T, transform_rms=rms)


def axis_improvement(true_pts, measured, corrected) -> dict:
    """Per-axis RMS error before/after and the improvement (thesis Table 11)."""
    t = _pts(true_pts, "true points")
    m = _pts(measured, "measured points")
    c = _pts(corrected, "corrected points")
    ok = np.isfinite(t).all(1) & np.isfinite(m).all(1) & np.isfinite(c).all(1)
    if not ok.any():
        raise ValueError("no finite point triples to compare")
    before = np.sqrt(np.mean((m[ok] - t[ok]) ** 2, axis=0))
    after = np.sqrt(np.mean((c[ok] - t[ok]) ** 2, axis=0))
    with np.errstate(invalid="ignore", divide="ignore"):
        imp = np.where(before > 0, 100.0 * (1 - after / before), 0.0)
    return {"rms_before": before, "rms_after": after, "improvement_pct": imp,
            "std_before": np.std(m[ok] - t[ok], axis=0),
            "std_after": np.std(c[ok] - t[ok], axis=0), "n": int(ok.sum())}
