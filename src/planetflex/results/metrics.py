"""Metrics of a results Dataset (docs/results.md; the paper's section 4 and what engineers add).

Every function takes a Dataset (or DataArray) that follows docs/results.md, with either the
``time`` dimension (dynamics) or the ``angle`` dimension (quasi-static) as its sample axis;
numpy kernels beside them do the arithmetic on plain arrays.

- load-sharing coefficient K_gamma = Np max_i F_i / sum_i F_i (Eq. 36, on mesh loads);
- stiffness-decomposition (SD) tooth loads F_l = F_mesh K_l / sum_l K_l (Eq. 35);
- vibration magnitude u_eq = sqrt(x^2 + y^2 + z^2) (Eq. 37) and its RMS over a window;
- one-sided amplitude spectra, with the mesh frequency f_m = zr f_c (f_c = carrier speed /
  2 pi) or, over carrier angle, the mesh order zr per revolution;
- face load factor KHbeta = peak line load / mean line load along the face width;
- dynamic factor KV = dynamic mesh load / quasi-static mesh load at the same carrier angle;
- transmission error statistics; separation events; steady-state detection.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

SAMPLE_DIMS = ("time", "angle")
MESHES = ("sun_planet", "ring_planet")
Window = tuple[float, float] | None


def sample_dim(obj: xr.Dataset | xr.DataArray) -> str:
    """The sample dimension (``time`` or ``angle``) of a results object."""
    for d in SAMPLE_DIMS:
        if d in obj.dims:
            return d
    raise ValueError(f"no sample dimension: expected one of {SAMPLE_DIMS}, got {tuple(obj.dims)}")


def select_window(obj: Any, window: Window) -> Any:
    """``obj`` restricted to samples with ``window[0] <= coordinate <= window[1]``."""
    if window is None:
        return obj
    d = sample_dim(obj)
    lo, hi = float(window[0]), float(window[1])
    if not hi >= lo:
        raise ValueError(f"window = {window!r}: the end must not precede the start")
    coord = np.asarray(obj[d].values, dtype=float)
    keep = (coord >= lo) & (coord <= hi)
    if not keep.any():
        raise ValueError(f"window = {window!r}: no {d} samples inside "
                         f"(the record spans {coord[0]:.6g} .. {coord[-1]:.6g})")
    return obj.isel({d: np.flatnonzero(keep)})


# ---------------------------------------------------------------- load sharing (Eq. 36)

def load_sharing_coefficient(loads: ArrayLike, axis: int = -1) -> FloatArray:
    """K_gamma = Np max_i F_i / sum_i F_i over the planets on ``axis`` (Eq. 36).

    NaN where the total load is zero.
    """
    f = np.asarray(loads, dtype=float)
    npl = f.shape[axis]
    total = f.sum(axis=axis)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(total != 0.0, npl * f.max(axis=axis) / np.where(total != 0, total, 1.0),
                       np.nan)
    return np.asarray(out, dtype=float)


#: K_gamma statistics (run summary, load-sharing figure) skip the samples whose mean mesh
#: load is below this share of its peak: from rest the first milliseconds carry a few per cent
#: of the load, where Np max F / sum F says nothing about sharing
LOADED_SHARE = 0.05


def loaded_samples(ds: xr.Dataset, mesh: str, fraction: float = LOADED_SHARE
                   ) -> NDArray[np.bool_]:
    """Samples whose mean ``mesh_load`` of ``mesh`` over the planets is at least ``fraction``
    (default :data:`LOADED_SHARE`) of its peak (the samples K_gamma statistics use)."""
    load = np.asarray(ds["mesh_load"].sel(mesh=mesh).values, dtype=float)
    if not load.size:
        return np.zeros(load.shape[:1], dtype=bool)
    mean = load.mean(axis=1)
    with np.errstate(invalid="ignore"):
        return np.asarray(mean >= fraction * np.nanmax(mean), dtype=bool)


def load_sharing(ds: xr.Dataset, mesh: str | None = "ring_planet") -> xr.DataArray:
    """K_gamma over the samples (Eq. 36) from ``mesh_load`` (sum of all slice loads of a mesh).

    ``mesh=None`` gives both meshes (dimension ``mesh``); the paper uses ``ring_planet``.
    """
    f = ds["mesh_load"]
    if mesh is not None:
        f = f.sel(mesh=mesh)
    kg = xr.apply_ufunc(load_sharing_coefficient, f, input_core_dims=[["planet"]],
                        dask="parallelized", output_dtypes=[float])
    kg.attrs = {"units": "1", "long_name": "load-sharing coefficient K_gamma (Eq. 36)"}
    return kg.rename("load_sharing")


def planet_mean_loads(ds: xr.Dataset, window: Window = None) -> xr.DataArray:
    """Per-planet time- (or angle-) mean mesh loads F_i over ``window``, (mesh, planet) [N]."""
    w = select_window(ds, window)
    f = w["mesh_load"].mean(sample_dim(w))
    f.attrs = {"units": "N", "long_name": "per-planet mean mesh load"}
    return f.rename("planet_mesh_load_mean")


def mean_load_sharing(ds: xr.Dataset, window: Window = None) -> xr.DataArray:
    """K_gamma of the per-planet mean mesh loads, Np max_i F_i / sum_i F_i per mesh: the
    design load-sharing factor (mesh phasing averages out over whole revolutions; the
    instantaneous Eq. 36 does not)."""
    f = planet_mean_loads(ds, window)
    kg = xr.apply_ufunc(load_sharing_coefficient, f, input_core_dims=[["planet"]],
                        dask="parallelized", output_dtypes=[float])
    kg.attrs = {"units": "1", "long_name": "K_gamma of the per-planet mean mesh loads"}
    return kg.rename("load_sharing_mean_load")


# ---------------------------------------------------------- SD tooth loads (Eq. 35)

def stiffness_split(pair_stiffness: ArrayLike, mesh_load: ArrayLike) -> FloatArray:
    """Eq. 35: F_l = F_mesh K_l / sum_l K_l along the last axis of ``pair_stiffness``.

    ``pair_stiffness`` (..., L): K_l = sum_k Theta_k k_k of each pair (0 out of contact);
    ``mesh_load`` (...). Pairs of a mesh with no stiffness at all get 0.
    """
    k = np.asarray(pair_stiffness, dtype=float)
    f = np.asarray(mesh_load, dtype=float)
    tot = k.sum(axis=-1, keepdims=True)
    share = np.divide(k, tot, out=np.zeros_like(k), where=tot > 0)
    return np.asarray(share * f[..., None], dtype=float)


def sd_tooth_loads(ds: xr.Dataset) -> xr.DataArray:
    """Stiffness-decomposition tooth loads (Eq. 35), dims (sample, planet, mesh, slot).

    The mesh load (sum of all slice forces of the mesh) is split over the engaged pairs in the
    ratio of their stiffness sum_k Theta k (``slice_stiffness`` summed over the slices).
    """
    k_pair = ds["slice_stiffness"].sum("slice")
    f_mesh = ds["slice_force"].sum(("slot", "slice"))
    out = xr.apply_ufunc(stiffness_split, k_pair, f_mesh, input_core_dims=[["slot"], []],
                         output_core_dims=[["slot"]], dask="parallelized",
                         output_dtypes=[float])
    out = out.transpose(*k_pair.dims)
    out.attrs = {"units": "N", "long_name": "stiffness-decomposition tooth load (Eq. 35)"}
    return out.rename("sd_tooth_load")


# ------------------------------------------------------------- vibration (Eq. 37)

def _axis_dim(da: xr.DataArray) -> str:
    for d in ("axis", "planet_axis"):
        if d in da.dims:
            return d
    raise ValueError(f"{da.name}: no axis dimension ('axis' or 'planet_axis') in {da.dims}")


def u_eq(disp: xr.DataArray, remove_mean: bool = False) -> xr.DataArray:
    """u_eq = sqrt(x^2 + y^2 + z^2) of a displacement (Eq. 37).

    The norm does not depend on the frame, so planet displacements (radial, tangential,
    axial) give the same u_eq as in the global frame. ``remove_mean`` first subtracts each
    component's mean over the samples (vibration about the static deflection).
    """
    ax = _axis_dim(disp)
    d = disp
    if remove_mean:
        d = d - d.mean(sample_dim(d))
    out: xr.DataArray = ((d ** 2).sum(ax)) ** 0.5
    out.attrs = {"units": disp.attrs.get("units", "m"),
                 "long_name": f"u_eq of {disp.attrs.get('long_name', disp.name)} (Eq. 37)"}
    return out


def rms(da: xr.DataArray, window: Window = None, remove_mean: bool = False) -> xr.DataArray:
    """Root mean square over the samples in ``window`` (sample mean: uniform sampling)."""
    d = sample_dim(da)
    x = select_window(da, window)
    if remove_mean:
        x = x - x.mean(d)
    out: xr.DataArray = ((x ** 2).mean(d)) ** 0.5
    out.attrs = {"units": da.attrs.get("units", ""), "long_name": f"RMS of {da.name}"}
    return out


def rms_vibration(ds: xr.Dataset, window: Window = None, remove_mean: bool = False
                  ) -> xr.Dataset:
    """RMS of u_eq (Eq. 37) of the sun, every planet, ring tooth and ring hole (Fig. 36).

    Variables ``sun_rms`` (), ``planet_rms`` (planet), ``ring_tooth_rms`` (ring_tooth),
    ``ring_hole_rms`` (hole) [m]; ``remove_mean`` as in :func:`u_eq` (the mean is taken over
    the window).
    """
    w = select_window(ds, window)
    names = {"sun": "sun_displacement", "planet": "planet_displacement",
             "ring_tooth": "ring_tooth_displacement", "ring_hole": "ring_hole_displacement"}
    out = {}
    for key, var in names.items():
        if var in w:
            r = rms(u_eq(w[var], remove_mean=remove_mean))
            r.attrs = {"units": "m", "long_name": f"RMS of u_eq (Eq. 37), {key.replace('_', ' ')}"}
            out[f"{key}_rms"] = r
    return xr.Dataset(out)


# ------------------------------------------------------------------- spectra

def amplitude_spectrum(signal: ArrayLike, spacing: float, taper: str = "hann",
                       remove_mean: bool = False) -> tuple[FloatArray, FloatArray]:
    """One-sided amplitude spectrum: a sine A sin(2 pi f t) at a bin frequency gives A at f.

    ``spacing`` is the sample spacing (s, or rad for carrier-angle samples); frequencies are
    in 1/spacing units. ``taper`` ``"hann"`` (periodic Hann, amplitude-corrected by its
    coherent gain) or ``"none"``. Returns (frequency, amplitude).
    """
    x = np.asarray(signal, dtype=float)
    n = x.size
    if n < 2:
        raise ValueError("a spectrum needs at least 2 samples")
    if not spacing > 0:
        raise ValueError(f"spacing = {spacing!r}: must be > 0")
    if remove_mean:
        x = x - x.mean()
    if taper == "hann":
        w = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)
    elif taper == "none":
        w = np.ones(n)
    else:
        raise ValueError(f"taper = {taper!r}: must be 'hann' or 'none'")
    amp = np.abs(np.fft.rfft(x * w)) / w.sum()
    amp[1:] *= 2.0
    if n % 2 == 0:
        amp[-1] *= 0.5                                  # the Nyquist bin has no mirror
    freq = np.asarray(np.fft.rfftfreq(n, spacing), dtype=float)
    return freq, np.asarray(amp, dtype=float)


def _uniform(coord: FloatArray, values: FloatArray) -> tuple[FloatArray, float]:
    """Values on a uniform grid with the same count (linear interpolation if needed)."""
    h = np.diff(coord)
    step = float((coord[-1] - coord[0]) / (coord.size - 1))
    if np.all(np.abs(h - step) <= 1e-6 * abs(step)):
        return values, step
    grid = coord[0] + step * np.arange(coord.size)
    return np.interp(grid, coord, values), step


def ring_teeth(ds: xr.Dataset) -> int:
    """zr from the ``ring_tooth`` dimension (or the ``ring_teeth`` attribute)."""
    if "ring_tooth" in ds.sizes:
        return int(ds.sizes["ring_tooth"])
    if "ring_teeth" in ds.attrs:
        return int(ds.attrs["ring_teeth"])
    raise ValueError("zr unknown: the Dataset has no ring_tooth dimension or ring_teeth attribute")


def carrier_speed(ds: xr.Dataset) -> xr.DataArray:
    """Carrier speed [rad/s]: the ``carrier_speed`` variable or d theta_c / dt."""
    if "carrier_speed" in ds:
        return ds["carrier_speed"]
    if "time" not in ds.dims:
        raise ValueError("carrier speed needs a time record")
    t = np.asarray(ds["time"].values, dtype=float)
    th = np.asarray(ds["theta_c"].values, dtype=float)
    return xr.DataArray(np.gradient(th, t), dims=("time",), coords={"time": ds["time"]},
                        attrs={"units": "rad/s", "long_name": "carrier speed"})


def mesh_frequency(ds: xr.Dataset, window: Window = None) -> float:
    """f_m = zr f_c [Hz], f_c the mean carrier speed / 2 pi in the window; over carrier angle
    (quasi-static) the mesh order zr [1/rev]."""
    zr = ring_teeth(ds)
    if sample_dim(ds) == "angle":
        return float(zr)
    w = select_window(carrier_speed(ds), window)
    return float(zr * float(w.mean()) / (2.0 * math.pi))


def spectrum(ds: xr.Dataset, var: str, window: Window = None, taper: str = "hann",
             remove_mean: bool = True, **index: Any) -> xr.DataArray:
    """Amplitude spectrum of ``ds[var]`` (selected by ``index``, e.g. planet=1,
    mesh="ring_planet") over the window.

    Over ``time`` the frequency is in Hz; over ``angle`` in orders (cycles per carrier
    revolution). Attributes: ``mesh_frequency`` (f_m = zr f_c, or zr orders), ``frequency_units``.
    Non-uniform samples are linearly interpolated onto a uniform grid of the same count.
    """
    d = sample_dim(ds)
    da = select_window(ds[var], window)
    if index:
        da = da.sel(index)
    if da.ndim != 1:
        raise ValueError(f"{var}: select one series (left dims {da.dims}) with keyword indices")
    coord = np.asarray(da[d].values, dtype=float)
    vals, step = _uniform(coord, np.asarray(da.values, dtype=float))
    f, a = amplitude_spectrum(vals, step, taper=taper, remove_mean=remove_mean)
    units = "Hz"
    if d == "angle":
        f = f * 2.0 * math.pi
        units = "1/rev"
    fm = mesh_frequency(ds, window if d == "time" else None)
    return xr.DataArray(a, dims=("frequency",), coords={"frequency": f},
                        name=f"{var}_spectrum",
                        attrs={"units": ds[var].attrs.get("units", ""),
                               "long_name": f"amplitude spectrum of {var}",
                               "frequency_units": units, "mesh_frequency": fm})


# ------------------------------------------------------------------ KHbeta, KV

def slice_widths(slice_z: ArrayLike) -> FloatArray:
    """Face-width share of each slice from the slice centres (cells between midpoints; the
    end cells extend half a neighbouring spacing, exact for equal slices)."""
    z = np.asarray(slice_z, dtype=float)
    if z.size == 1:
        return np.ones(1)
    mid = 0.5 * (z[1:] + z[:-1])
    edges = np.concatenate([[z[0] - (mid[0] - z[0])], mid, [z[-1] + (z[-1] - mid[-1])]])
    return np.asarray(np.diff(edges), dtype=float)


def face_load_factor(slice_force: ArrayLike, widths: ArrayLike) -> FloatArray:
    """KHbeta = max_k w_k / w_mean, w_k = sum_slots F_k / b_k the line load at slice k and
    w_mean = sum F / sum b_k (ISO 6336-1 definition of the face load factor).

    ``slice_force`` (..., L, Nk). NaN where the mesh carries no load.
    """
    f = np.asarray(slice_force, dtype=float).sum(axis=-2)            # (..., Nk)
    b = np.asarray(widths, dtype=float)
    line = f / b
    mean = f.sum(axis=-1) / b.sum()
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(mean > 0, line.max(axis=-1) / np.where(mean > 0, mean, 1.0), np.nan)
    return np.asarray(out, dtype=float)


def khbeta(ds: xr.Dataset) -> xr.DataArray:
    """Face load factor KHbeta per sample, planet and mesh from ``slice_force``."""
    sf = ds["slice_force"]
    z = ds["slice_z"].values if "slice_z" in ds.coords else np.arange(sf.sizes["slice"])
    b = slice_widths(z)
    out = xr.apply_ufunc(face_load_factor, sf, kwargs={"widths": b},
                         input_core_dims=[["slot", "slice"]], dask="parallelized",
                         output_dtypes=[float])
    out.attrs = {"units": "1", "long_name": "face load factor KHbeta (peak / mean line load)"}
    return out.rename("khbeta")


def mean_face_load_factor(ds: xr.Dataset, window: Window = None) -> xr.DataArray:
    """Face load factor of the mean line load, per planet and mesh: KHbeta (ISO 6336-1,
    :func:`face_load_factor`) of the slice forces averaged over the samples of ``window``.

    The instantaneous :func:`khbeta` of a helical mesh also holds the moving contact pattern
    (pairs entering and leaving across the face); averaged over many mesh cycles only the
    face-width distribution of the load remains (misalignment, twist, tilt), which is what
    the ISO factor describes."""
    w = select_window(ds, window)
    sf = w["slice_force"].mean(sample_dim(w))
    z = w["slice_z"].values if "slice_z" in w.coords else np.arange(sf.sizes["slice"])
    out = xr.apply_ufunc(face_load_factor, sf, kwargs={"widths": slice_widths(z)},
                         input_core_dims=[["slot", "slice"]], dask="parallelized",
                         output_dtypes=[float])
    out.attrs = {"units": "1", "long_name": "face load factor KHbeta of the mean line load"}
    return out.rename("khbeta_mean_load")


def _qs_theta(qs: xr.Dataset) -> FloatArray:
    return np.asarray(qs["theta_c"].values if "theta_c" in qs else qs["angle"].values, dtype=float)


def kv_series(dyn: xr.Dataset, qs: xr.Dataset, window: Window = None) -> xr.DataArray:
    """KV(t) = F_dyn(t) / F_qs(theta_c(t)): the dynamic mesh load over the quasi-static one at
    the same carrier angle (periodic linear interpolation; ``qs`` must cover a revolution)."""
    if sample_dim(dyn) != "time" or sample_dim(qs) != "angle":
        raise ValueError("kv_series needs a time record and a quasi-static (angle) record")
    th = _qs_theta(qs)
    span = th.max() - th.min()
    step = np.median(np.diff(np.sort(th))) if th.size > 1 else 2 * math.pi
    if span + step < 2.0 * math.pi * (1 - 1e-6):
        raise ValueError(f"quasi-static record spans {span:.6g} rad: kv_series needs a full "
                         "carrier revolution")
    d = select_window(dyn, window)
    fq = qs["mesh_load"].transpose("angle", ...)
    tc = np.mod(np.asarray(d["theta_c"].values, dtype=float), 2.0 * math.pi)
    order = np.argsort(np.mod(th, 2 * math.pi))
    thq = np.mod(th, 2 * math.pi)[order]
    vals = np.asarray(fq.values, dtype=float)[order]
    ref = np.empty((tc.size,) + vals.shape[1:])
    flat = vals.reshape(vals.shape[0], -1)
    ref_flat = ref.reshape(tc.size, -1)
    for j in range(flat.shape[1]):
        ref_flat[:, j] = np.interp(tc, thq, flat[:, j], period=2 * math.pi)
    fd = d["mesh_load"].transpose("time", *fq.dims[1:])
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(ref != 0, fd.values / np.where(ref != 0, ref, 1.0), np.nan)
    out = xr.DataArray(ratio, dims=fd.dims, coords=fd.coords,
                       attrs={"units": "1", "long_name": "dynamic factor KV(t)"})
    return out.rename("kv")


def kv(dyn: xr.Dataset, qs: xr.Dataset, window: Window = None) -> xr.DataArray:
    """KV = max_t F_dyn / max_theta F_qs per planet and mesh: the peak dynamic mesh load over
    the peak quasi-static mesh load (same torque), dims (planet, mesh)."""
    fd = select_window(dyn["mesh_load"], window).max(sample_dim(dyn))
    fq = qs["mesh_load"].max(sample_dim(qs))
    out = fd / fq
    out.attrs = {"units": "1", "long_name": "dynamic factor KV (peak dynamic / peak static)"}
    return out.rename("kv")


# --------------------------------------------------------- transmission error

@dataclass(frozen=True)
class TransmissionErrorStats:
    """Statistics of the (angular) transmission error of the load node [rad]."""

    mean: float
    minimum: float
    maximum: float
    peak_to_peak: float
    rms_ac: float          # RMS of the mean-removed TE

    def as_dict(self) -> dict[str, float]:
        """Plain dict (for tables and JSON)."""
        return asdict(self)


def transmission_error_stats(ds: xr.Dataset, window: Window = None) -> TransmissionErrorStats:
    """Mean, extremes, peak-to-peak and AC RMS of ``transmission_error`` over the window."""
    x = np.asarray(select_window(ds["transmission_error"], window).values, dtype=float)
    m = float(x.mean())
    return TransmissionErrorStats(mean=m, minimum=float(x.min()), maximum=float(x.max()),
                                  peak_to_peak=float(x.max() - x.min()),
                                  rms_ac=float(np.sqrt(np.mean((x - m) ** 2))))


# ------------------------------------------------------------ separation events

@dataclass(frozen=True)
class SeparationEvent:
    """A run of consecutive samples where an in-window slice of a mesh carried no load.

    ``start`` / ``end``: sample coordinates (s or rad) of the first and last flagged sample.
    """

    planet: int
    mesh: str
    start: float
    end: float
    samples: int

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (for tables and JSON)."""
        return asdict(self)


def separation_flags(ds: xr.Dataset) -> xr.DataArray:
    """1 where an in-window slice carried no force: ``separated``, or, when absent, slices with
    stiffness > 0 (in the contact window) and force <= 0."""
    if "separated" in ds:
        return ds["separated"]
    win = ds["slice_stiffness"] > 0
    return (win & (ds["slice_force"] <= 0)).any(("slot", "slice")).astype(np.int8)


def runs(flags: ArrayLike) -> list[tuple[int, int]]:
    """(first, last) indices of the runs of true values in a 1-D array."""
    f = np.asarray(flags).astype(bool).astype(np.int8)
    edges = np.diff(np.concatenate([[0], f, [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def separation_events(ds: xr.Dataset, window: Window = None) -> list[SeparationEvent]:
    """Contact-loss intervals per planet and mesh, in order of planet, mesh, start."""
    d = sample_dim(ds)
    flags = select_window(separation_flags(ds), window).transpose(d, "planet", "mesh")
    coord = np.asarray(flags[d].values, dtype=float)
    out: list[SeparationEvent] = []
    for i, p in enumerate(flags["planet"].values):
        for j, m in enumerate(flags["mesh"].values):
            for a, b in runs(flags.values[:, i, j]):
                out.append(SeparationEvent(planet=int(p), mesh=str(m), start=float(coord[a]),
                                           end=float(coord[b]), samples=b - a + 1))
    return out


# --------------------------------------------------------------- steady state

def settled_window(ds: xr.Dataset) -> tuple[float, float] | None:
    """``(settle_time, last time)`` of a time record whose ``settle_time`` attribute (the
    start-up of a run from rest, ``solver.settle_time``) leaves samples after it; ``None``
    for quasi-static records, runs without a start-up, or runs shorter than it."""
    if sample_dim(ds) != "time":
        return None
    settle = float(ds.attrs.get("settle_time", 0.0))
    end = float(ds["time"].values[-1])
    return (settle, end) if 0 < settle < end else None


def steady_window(ds: xr.Dataset, rel_tol: float = 1e-3, before: float | None = None,
                  average_over: float | None = None, min_length: float = 0.0
                  ) -> tuple[float, float] | None:
    """The longest window ending at the last sample (or at the last sample <= ``before``) in
    which the carrier speed varies by at most ``rel_tol`` of its largest magnitude there.

    ``average_over`` [s]: a moving average of that length is applied first (e.g. a few mesh
    periods, to look through the mesh-frequency ripple). ``None`` if the window is shorter
    than ``min_length`` or than 2 samples. Quasi-static records are steady throughout.
    """
    if not rel_tol > 0:
        raise ValueError(f"rel_tol = {rel_tol!r}: must be > 0")
    if sample_dim(ds) == "angle":
        a = ds["angle"].values
        return float(a[0]), float(a[-1])
    w = carrier_speed(ds)
    if before is not None:
        w = w.sel(time=slice(None, before))
    t = np.asarray(w["time"].values, dtype=float)
    v = np.asarray(w.values, dtype=float)
    if average_over is not None and average_over > 0 and t.size > 1:
        n = max(1, int(round(average_over / float(np.median(np.diff(t))))))
        if n > 1 and n <= v.size:
            v = np.convolve(v, np.ones(n) / n, mode="valid")
            t = t[n - 1:]
    if t.size < 2:
        return None
    r = v[::-1]
    hi = np.maximum.accumulate(r)
    lo = np.minimum.accumulate(r)
    mag = np.maximum(np.abs(hi), np.abs(lo))
    ok = (hi - lo) <= rel_tol * mag
    bad = np.flatnonzero(~ok)
    n_ok = r.size if bad.size == 0 else int(bad[0])
    if n_ok < 2:
        return None
    start, end = float(t[t.size - n_ok]), float(t[-1])
    if end - start < min_length:
        return None
    return start, end


# ----------------------------------------------------------- spectral lines

#: the lower edge of the "dominant" line: below it the hole passing (20 f_c = 4.1 Hz for the
#: reference stage) and planet passing may dominate for a physical reason, reported apart
LOW_FREQUENCY_HZ = 10.0


def spectral_lines(ds: xr.Dataset, window: Window = None, planet: int = 1,
                   mesh: str = "sun_planet", split_hz: float = LOW_FREQUENCY_HZ
                   ) -> tuple[float, float, float, float]:
    """(dominant_frequency_hz, its amplitude, low_frequency_line_hz, its amplitude) of the
    mesh-force spectrum of ``planet``'s ``mesh`` (mean removed, Hann): the largest line
    above ``split_hz`` and the largest line in (0, split_hz] (NaN where the record cannot
    resolve it). Time records only."""
    if sample_dim(ds) != "time":
        raise ValueError("spectral lines need a time record")
    sp = spectrum(ds, "mesh_load", window, planet=planet, mesh=mesh)
    f = np.asarray(sp["frequency"].values, dtype=float)
    a = np.asarray(sp.values, dtype=float)
    nan = float("nan")
    hi = np.flatnonzero(f > split_hz)
    lo = np.flatnonzero((f > 0.0) & (f <= split_hz))
    fd, ad = (float(f[hi[np.argmax(a[hi])]]), float(a[hi].max())) if hi.size else (nan, nan)
    fl, al = (float(f[lo[np.argmax(a[lo])]]), float(a[lo].max())) if lo.size else (nan, nan)
    return fd, ad, fl, al


def percentile(values: ArrayLike, q: float) -> float:
    """The q-th percentile over time (or angle) samples, linear interpolation between order
    statistics (numpy's default); NaN for no samples."""
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    return float(np.percentile(v, q)) if v.size else float("nan")


# ------------------------------------------------------------------ summary

#: the canonical window of :func:`summary`: the settled samples (:func:`settled_window`)
SETTLED = "settled"


def _resolve_window(ds: xr.Dataset, window: Window | str) -> Window:
    if window == SETTLED:
        return settled_window(ds)
    if isinstance(window, str):
        raise ValueError(f"window = {window!r}: give (start, end), None or 'settled'")
    return window


def _kgamma_figures(ds: xr.Dataset, w: xr.Dataset, mesh: str, tag: str,
                    loaded_fraction: float) -> dict[str, float]:
    """K_gamma figures of ``mesh`` over the loaded samples of the window ``w`` (``ds``: the
    whole record, which says which samples are loaded)."""
    nan = float("nan")
    if "mesh_load" not in w:
        return dict.fromkeys((f"kgamma_{tag}_max", f"kgamma_{tag}_mean", f"kgamma_{tag}_p95",
                              f"kgamma_mean_load_{tag}", f"mesh_load_mean_{tag}",
                              f"peak_mesh_load_{tag}"), nan)
    d = sample_dim(w)
    loaded = xr.DataArray(loaded_samples(ds, mesh, loaded_fraction), dims=(d,),
                          coords={d: ds[d]}).sel({d: w[d]}).values
    lw = w.isel({d: np.flatnonzero(loaded)})
    kg = np.asarray(load_sharing(lw, mesh).values, dtype=float)
    finite = kg[np.isfinite(kg)]
    load = lw["mesh_load"].sel(mesh=mesh)
    return {f"kgamma_{tag}_max": float(finite.max()) if finite.size else nan,
            f"kgamma_{tag}_mean": float(finite.mean()) if finite.size else nan,
            f"kgamma_{tag}_p95": percentile(kg, 95.0),
            f"kgamma_mean_load_{tag}": (float(mean_load_sharing(lw).sel(mesh=mesh))
                                        if lw.sizes[d] else nan),
            f"mesh_load_mean_{tag}": float(load.mean()) if load.size else nan,
            f"peak_mesh_load_{tag}": float(w["mesh_load"].sel(mesh=mesh).max())}


def summary(ds: xr.Dataset, window: Window | str = SETTLED,
            loaded_fraction: float = LOADED_SHARE) -> dict[str, float]:
    """The figures of a run or sweep (run summary, study tables): one key scheme, one window.

    ``window``: ``"settled"`` (default, the canonical window: after the start-up,
    :func:`settled_window`; every sample of a quasi-static sweep or a run without a
    start-up), ``None`` (every sample) or (start, end). The K_gamma figures (Eq. 36: max,
    mean, P95 over the samples, ``kgamma_mean_load_*`` of the per-planet mean loads) and
    ``mesh_load_mean_*`` use the loaded samples of the window only: those whose mean mesh
    load is at least ``loaded_fraction`` of its peak over the record
    (:func:`loaded_samples`). The others use every sample of the window: peak tooth and mesh
    loads, max KHbeta (instantaneous) and KHbeta of the mean line load (worst planet), RMS
    u_eq (Eq. 37) of the sun, planet 1, ring tooth 1, ring hole 1 and the largest over ring
    teeth and holes, TE peak-to-peak, the dominant mesh-force line above 10 Hz and the
    largest below it (planet 1, sun-planet; time records), separation-event count.
    ``kgamma_max`` is the larger of the two meshes'. Missing variables give NaN."""
    w = select_window(ds, _resolve_window(ds, window))
    out: dict[str, float] = {}
    d = sample_dim(w)
    coord = np.asarray(w[d].values, dtype=float)
    out["window_start"], out["window_end"] = float(coord[0]), float(coord[-1])
    nan = float("nan")
    for mesh, tag in (("ring_planet", "ring"), ("sun_planet", "sun")):
        out.update(_kgamma_figures(ds, w, mesh, tag, loaded_fraction))
        out[f"peak_tooth_load_{tag}"] = (float(w["tooth_load"].sel(mesh=mesh).max())
                                         if "tooth_load" in w else nan)
        out[f"khbeta_{tag}_max"] = (float(khbeta(w.sel(mesh=[mesh])).max())
                                    if "slice_force" in w else nan)
        out[f"face_load_factor_{tag}"] = (
            float(mean_face_load_factor(w.sel(mesh=[mesh])).max()) if "slice_force" in w
            else nan)
    out["kgamma_max"] = float(np.nanmax([out["kgamma_ring_max"], out["kgamma_sun_max"]])) \
        if np.isfinite([out["kgamma_ring_max"], out["kgamma_sun_max"]]).any() else nan
    out.update(_vibration_figures(w))
    lines = (nan, nan, nan, nan)
    if d == "time" and "mesh_load" in w and w.sizes["time"] >= 8:
        lines = spectral_lines(w)
    (out["dominant_frequency_hz"], out["dominant_line_amplitude"],
     out["low_frequency_line_hz"], out["low_frequency_line_amplitude"]) = lines
    has_flags = "separated" in w or ("slice_stiffness" in w and "slice_force" in w)
    out["separation_events"] = float(len(separation_events(w))) if has_flags else nan
    return out


def _vibration_figures(w: xr.Dataset) -> dict[str, float]:
    """RMS u_eq (Eq. 37) and TE peak-to-peak of the window ``w`` (NaN where missing)."""
    nan = float("nan")
    r = rms_vibration(w)
    out = {"rms_ueq_sun": float(r["sun_rms"]) if "sun_rms" in r else nan,
           "rms_ueq_planet1": float(r["planet_rms"][0]) if "planet_rms" in r else nan}
    for key, var in (("ring_tooth", "ring_tooth_rms"), ("ring_hole", "ring_hole_rms")):
        out[f"rms_ueq_{key}1"] = float(r[var][0]) if var in r else nan
        out[f"rms_ueq_{key}_max"] = float(r[var].max()) if var in r else nan
    out["te_peak_to_peak"] = (transmission_error_stats(w).peak_to_peak
                              if "transmission_error" in w else nan)
    return out


#: run attributes the run summary repeats
RUN_ATTRS = ("steps", "steps_per_second", "wall_time", "max_residual", "spectral_radius",
             "omega_dt_max")


def summary_basis(ds: xr.Dataset, loaded_fraction: float = LOADED_SHARE) -> str:
    """The samples :func:`summary`'s K_gamma figures use, in words (canonical window)."""
    settle = float(ds.attrs.get("settle_time", 0.0)) if sample_dim(ds) == "time" else 0.0
    loaded = f"mean mesh load at least {loaded_fraction:.0%} of its peak"
    if settled_window(ds) is not None:
        return (f"t >= {settle:g} s (the start-up is excluded: solver.settle_time) and "
                f"{loaded}")
    if settle > 0:
        return (f"all samples with {loaded} (the run is shorter than solver.settle_time = "
                f"{settle:g} s)")
    return f"samples whose mean mesh load is at least {loaded_fraction:.0%} of its peak"


def run_summary(ds: xr.Dataset, loaded_fraction: float = LOADED_SHARE) -> dict[str, Any]:
    """The summary of a run or sweep as the ``run``, ``quasistatic`` and ``plot`` commands
    print it: what ran (status, model, ring, carrier, start), the final state, the figures of
    :func:`summary` over the canonical window, the K_gamma maximum of the loaded start-up
    samples (``kgamma_max_startup``, when the window excludes a start-up), sample counts
    (``separation_samples``: samples where some mesh had a separated slice;
    ``coast_contact_samples``), the solver's figures and the warnings. Figures that the record
    does not define (NaN in :func:`summary`: the spectrum lines of a quasi-static sweep, RMS
    values of bodies it does not hold) are left out, so that ``--json`` holds no NaN."""
    out: dict[str, Any] = {"status": ds.attrs.get("status", ""),
                           "model": ds.attrs.get("model", "")}
    for key in ("ring", "carrier", "start"):
        if key in ds.attrs:
            out[key] = ds.attrs[key]
    d = sample_dim(ds)
    if "carrier_speed" in ds:
        out["final_carrier_speed"] = float(ds.carrier_speed[-1])
        out["final_sun_speed"] = float(ds.sun_speed[-1])
        out["simulated_time"] = float(ds[d][-1])
    out["final_theta_c"] = float(ds.theta_c[-1])
    out.update({k: v for k, v in summary(ds, SETTLED, loaded_fraction).items()
                if not (isinstance(v, float) and math.isnan(v))})
    out["kgamma_basis"] = summary_basis(ds, loaded_fraction)
    window = settled_window(ds)
    if window is not None and "mesh_load" in ds:
        early = np.asarray(ds[d].values, dtype=float) < window[0]
        kg = [load_sharing(ds, m).values[early & loaded_samples(ds, m, loaded_fraction)]
              for m in MESHES]
        vals = np.concatenate(kg)
        if np.isfinite(vals).any():
            out["kgamma_max_startup"] = float(np.nanmax(vals))
    flags = [x for x in ("planet", "mesh") if x in ds.separated.dims]
    out["separation_samples"] = int(ds.separated.any(flags).sum())
    out["samples"] = int(ds.sizes[d])
    if "coast_contact" in ds:
        out["coast_contact_samples"] = int(ds.coast_contact.any(flags).sum())
    for key in RUN_ATTRS:
        if key in ds.attrs:
            out[key] = ds.attrs[key]
    if "warnings" in ds.attrs:
        out["warnings"] = [line for line in str(ds.attrs["warnings"]).splitlines() if line]
    return out
