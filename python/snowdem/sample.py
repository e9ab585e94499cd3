"""Snow samples: the specification (SampleSpec), the generated packing (Sample) and its
measured properties. Generation itself (gravitational deposition, compaction, bond network)
is in generate.py.

The paper's samples (Part II, sect. 3.1): cylinders filled by gravitational deposition, grain
radii from a linear distribution r = r_min + x (r_max - r_min), x = random(0..1), with
r_min = 2.356 mm and r_max = 2.604 mm (mean 2.48 mm); bonding set by the mean number of bonds
per grain N_b (eq. 18) and the bond-to-grain radius ratio r_b / r_g.
"""
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
import math

import numpy as np

from . import _core
from ._units import check_int, check_number, check_range, check_str, kelvin

ICE_DENSITY = 917.0  # kg/m^3, as the C++ core (units.hpp)

#: densities (kg/m^3) the generator can reach: cohesive deposition gives solid fractions
#: down to about 0.2, compaction of a frictionless deposit up to about 0.66
DENSITY_RANGE = (200.0, 620.0)
#: limits of a SampleSpec (m): grains of snow are millimetres, moulds centimetres
MAX_GRAIN_RADIUS = 0.1
MAX_MOULD_SIZE = 100.0
MAX_GRAINS = 2_000_000


@dataclass
class SampleSpec:
    """What sample to make. Lengths in m, density in kg/m^3, times in s, temperature in C.

    geometry: "cylinder" (radius, height) or "box" (width, depth, height).
    coordination: target mean number of bonds per grain N_b (eq. 18).
    bond_ratio: neck radius over the mean grain radius, r_b / r_g.
    sintering_age: optional time (s) the bonded sample sinters at rest at
    sintering_temperature_c (default: temperature_c) before the test; bonds grow by the
    sintering law and touching unbonded grains sinter new bonds.
    """
    density: float = 408.0
    radius_min: float = 2.356e-3
    radius_max: float = 2.604e-3
    geometry: str = "cylinder"
    radius: float = 0.025
    height: float = 0.05
    width: float = 0.05
    depth: float = 0.05
    coordination: float = 3.0
    bond_ratio: float = 0.5
    temperature_c: float = -10.0
    seed: int = 0
    sintering_age: float = 0.0
    sintering_temperature_c: float = None
    max_bond_gap: float = 0.1  # largest gap bridged by a bond, in mean grain radii

    def validate(self):
        """Refuse a specification that cannot be reached, naming the limit, before any work."""
        lo, hi = DENSITY_RANGE
        check_range(self.density, "density", lo, hi, "kg/m^3")
        rmin = check_range(self.radius_min, "radius_min", 0.0, MAX_GRAIN_RADIUS, "m", lo_open=True)
        rmax = check_range(self.radius_max, "radius_max", 0.0, MAX_GRAIN_RADIUS, "m", lo_open=True)
        if rmax < rmin:
            raise ValueError(f"radius_max = {self.radius_max} m is below radius_min = {self.radius_min} m")
        check_str(self.geometry, "geometry", ("cylinder", "box"))
        d = 2 * self.mean_radius
        dims = ({"radius": self.radius, "height": self.height} if self.geometry == "cylinder"
                else {"width": self.width, "depth": self.depth, "height": self.height})
        for name, value in dims.items():
            size = check_range(value, name, 0.0, MAX_MOULD_SIZE, "m", lo_open=True)
            span = 2 * size if name == "radius" else size
            if span < 4 * d:
                raise ValueError(f"{name} = {size} m is too small: the mould must span at least 4 grain "
                                 f"diameters ({4 * d:.4g} m{', i.e. radius >= %.4g m' % (2 * d) if name == 'radius' else ''})")
        check_range(self.coordination, "coordination", 0.0, 8.0)
        check_range(self.bond_ratio, "bond_ratio", 0.0, rmin / self.mean_radius, lo_open=True)
        kelvin(self.temperature_c)
        if self.sintering_temperature_c is not None:
            kelvin(self.sintering_temperature_c, "sintering_temperature_c")
        check_range(self.sintering_age, "sintering_age", 0.0, 1e9, "s")
        check_range(self.max_bond_gap, "max_bond_gap", 0.0, 1.0)
        check_int(self.seed, "seed", lo=0)
        n = self.expected_grains()
        sizes = ", ".join(f"{k} = {v:.4g} m" for k, v in dims.items())
        if n < 20:
            raise ValueError(f"the mould ({sizes}) holds only {n} grains at density {self.density} kg/m^3: "
                             "make it larger")
        if n > MAX_GRAINS:
            from ._resources import generation_bytes

            raise ValueError(f"the mould ({sizes}) would hold {n} grains: above the {MAX_GRAINS:,} this generator "
                             f"allows (generating it would need about {generation_bytes(n) / 1e9:.1f} GB); "
                             "make it smaller")
        return self

    @property
    def mean_radius(self):
        return 0.5 * (self.radius_min + self.radius_max)

    @property
    def volume(self):
        if self.geometry == "cylinder":
            return math.pi * self.radius ** 2 * self.height
        return self.width * self.depth * self.height

    @property
    def area(self):
        return self.volume / self.height

    def mean_grain_volume(self):
        # E[r^3] for r uniform on [a, b]: (b^4 - a^4) / (4 (b - a))
        a, b = self.radius_min, self.radius_max
        m3 = a ** 3 if b == a else (b ** 4 - a ** 4) / (4 * (b - a))
        return 4.0 / 3.0 * math.pi * m3

    def expected_grains(self):
        # a grain volume that underflows to zero (radii below about 1e-100 m) means no finite count
        grain_mass = ICE_DENSITY * self.mean_grain_volume()
        n = self.density * self.volume / grain_mass if grain_mass > 0 else math.inf
        if not math.isfinite(n):
            raise ValueError(f"the mould of this SampleSpec would hold {n} grains: check its sizes "
                             f"(radius_min = {self.radius_min}, radius = {self.radius}, height = {self.height} m)")
        return int(round(n))

    def to_dict(self):
        return asdict(self)

    @classmethod
    def from_dict(cls, d):
        """A SampleSpec from a dict of its fields; unknown fields are refused (naming them)."""
        if not isinstance(d, Mapping):
            raise TypeError(f"a SampleSpec is made from a dict of its fields, got {type(d).__name__}")
        unknown = [k for k in d if k not in cls.__dataclass_fields__]
        if unknown:
            raise ValueError(f"unknown SampleSpec field(s): {', '.join(sorted(map(str, unknown)))}; "
                             f"known: {', '.join(cls.__dataclass_fields__)}")
        return cls(**d)


class Sample(_core.Sample):
    """A packing of ice grains with its bonds, the mould it was made in and what was measured.

    Sample(positions (n, 3) m, radii (n,) m, bonds (m, 2) = None, bond_radii (m,) m = None)
    """

    def __init__(self, positions, radii, bonds=None, bond_radii=None, *, spec=None, mould=None, info=None):
        super().__init__(_float_array(positions, "positions", "m"), _float_array(radii, "radii", "m"),
                         None if bonds is None else _index_array(bonds, "bonds"),
                         None if bond_radii is None else _float_array(bond_radii, "bond_radii", "m"))
        if spec is not None and not isinstance(spec, SampleSpec):
            raise TypeError(f"spec must be a snowdem.SampleSpec or None, got {type(spec).__name__}")
        self.spec = spec
        self.mould = check_mould(mould) if mould is not None else infer_mould(self.positions, self.radii)
        if info is not None and not isinstance(info, Mapping):
            raise TypeError(f"info must be a dict or None, got {type(info).__name__}")
        self.info = dict(info) if info is not None else {}

    def __reduce__(self):  # pickling, for process pools
        bonds = self.bonds if self.n_bonds else None
        radii_b = self.bond_radii if self.n_bonds else None
        return (_rebuild_sample, (self.positions, self.radii, bonds, radii_b, self.spec, self.mould, self.info))

    # measured properties -------------------------------------------------------------
    def grain_volume(self):
        """Ice volume (m^3) with the overlap lenses of touching grains counted once."""
        return grain_volume(self.positions, self.radii)

    def density(self):
        """Bulk density (kg/m^3): the ice inside the mould, overlaps counted once, over the
        mould volume (for a hand-made sample the mould is the cylinder around its grains)."""
        return measured_density(self.positions, self.radii, self.mould)

    def coordination(self):
        """Mean number of bonds per grain, N_b = 2 n_bonds / n_grains (eq. 18)."""
        return 2.0 * self.n_bonds / self.n_grains

    def bond_ratio(self):
        """Mean neck radius over the mean grain radius."""
        if self.n_bonds == 0:
            return 0.0
        return float(np.mean(self.bond_radii) / np.mean(self.radii))

    def summary(self):
        return {"n_grains": int(self.n_grains), "n_bonds": int(self.n_bonds), "density": self.density(),
                "coordination": self.coordination(), "bond_ratio": self.bond_ratio(), **self.mould}

    def with_bonds(self, bonds, bond_radii, info=None):
        """The same grains with another bond network."""
        return Sample(self.positions, self.radii, bonds, bond_radii, spec=self.spec, mould=self.mould,
                      info={**self.info, **(info or {})})

    def with_bonds_by_grain(self):
        """The same sample with its bonds listed by grain (first grain, then second), and the order:
        bond k of the new sample is bond order[k] of this one (so ``outputs[np.argsort(order)]``
        gives a run's per-bond outputs in this sample's order). The engine keeps a sample's bond
        order as its memory layout; listed by grain, a paper-size sample ran x1.41 faster on two
        threads than on one, listed at random no faster (docs/samples.md, step 7).
        `generate_sample` lists its bonds so already; each bond keeps its two grains as given."""
        if not self.n_bonds:
            return self, np.zeros(0, np.int64)
        b = np.asarray(self.bonds)
        order = np.lexsort((b[:, 1], b[:, 0]))
        return self.with_bonds(b[order], np.asarray(self.bond_radii)[order]), order

    def save(self, path):
        from .store import save_sample
        save_sample(self, path)

    @classmethod
    def load(cls, path):
        from .store import load_sample
        return load_sample(path)


def _float_array(value, name, unit):
    """An array of real numbers; strings, objects and complex numbers are refused by name."""
    try:
        a = np.asarray(value)
    except Exception as e:  # noqa: BLE001 - ragged lists and the like
        raise TypeError(f"{name} must be an array of numbers ({unit}): {e}") from None
    if a.dtype == bool or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise TypeError(f"{name} must be an array of real numbers ({unit}), got an array of {a.dtype}")
    return a.astype(float)


def _index_array(value, name):
    """An array of grain indices: integers, or floats that are whole numbers."""
    try:
        a = np.asarray(value)
    except Exception as e:  # noqa: BLE001
        raise TypeError(f"{name} must be an array of grain indices: {e}") from None
    if a.size == 0:
        return a.astype(np.int64).reshape(-1, 2) if a.ndim <= 1 else a.astype(np.int64)
    if np.issubdtype(a.dtype, np.floating):
        if not np.all(np.isfinite(a)) or np.any(a != np.round(a)):
            raise ValueError(f"{name} must hold whole grain indices, got non-integer values")
    elif not np.issubdtype(a.dtype, np.integer) or a.dtype == bool:
        raise TypeError(f"{name} must be an array of grain indices (integers), got an array of {a.dtype}")
    if np.any(a < 0) or np.any(a > np.iinfo(np.int64).max // 2):
        raise ValueError(f"{name} holds a grain index out of range ({a.min()} .. {a.max()}): indices are >= 0")
    return a.astype(np.int64)


def check_mould(mould):
    """A mould dict: geometry 'cylinder' (radius) or 'box' (width, depth), z_min < z_max, all in m."""
    if not isinstance(mould, Mapping):
        raise TypeError(f"mould must be a dict, got {type(mould).__name__}")
    m = dict(mould)
    geometry = m.get("geometry")
    if geometry not in ("cylinder", "box"):
        raise ValueError(f"mould geometry = {geometry!r} is not known: 'cylinder' or 'box'")
    need = ("radius",) if geometry == "cylinder" else ("width", "depth")
    for k in need + ("z_min", "z_max"):
        if k not in m:
            raise ValueError(f"mould ({geometry}) lacks {k!r}")
        m[k] = check_number(m[k], f"mould {k}", "m")
        if not math.isfinite(m[k]) or (k in need and m[k] <= 0):
            raise ValueError(f"mould {k} = {m[k]} m is not allowed: it must be finite{' and > 0' if k in need else ''}")
    for k in ("centre_x", "centre_y"):
        m[k] = check_number(m.get(k, 0.0), f"mould {k}", "m")
    if not m["z_max"] > m["z_min"]:
        raise ValueError(f"mould z_max = {m['z_max']} m must lie above z_min = {m['z_min']} m")
    return m


def _rebuild_sample(positions, radii, bonds, bond_radii, spec, mould, info):
    return Sample(positions, radii, bonds, bond_radii, spec=spec, mould=mould, info=info)


def infer_mould(positions, radii):
    """A cylinder around the grains (axis along z through their centroid)."""
    pos = np.asarray(positions)
    r = np.asarray(radii)
    c = pos[:, :2].mean(axis=0)
    rad = float(np.max(np.hypot(pos[:, 0] - c[0], pos[:, 1] - c[1]) + r))
    return {"geometry": "cylinder", "centre_x": float(c[0]), "centre_y": float(c[1]), "radius": rad,
            "z_min": float(np.min(pos[:, 2] - r)), "z_max": float(np.max(pos[:, 2] + r))}


def mould_area(mould):
    if mould["geometry"] == "cylinder":
        return math.pi * mould["radius"] ** 2
    return mould["width"] * mould["depth"]


def grain_volume(positions, radii):
    from scipy.spatial import cKDTree
    pos = np.asarray(positions)
    r = np.asarray(radii)
    v = 4.0 / 3.0 * math.pi * np.sum(r ** 3)
    tree = cKDTree(pos)
    pairs = tree.query_pairs(2 * r.max(), output_type="ndarray")
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        d = np.linalg.norm(pos[j] - pos[i], axis=1)
        a, b = r[i], r[j]
        m = d < a + b
        d, a, b = d[m], a[m], b[m]
        # volume of the lens of two intersecting spheres
        lens = math.pi * (a + b - d) ** 2 * (d ** 2 + 2 * d * (a + b) - 3 * (a - b) ** 2) / (12 * d)
        v -= lens.sum()
    return float(v)


def _cap_volume(r, h):
    """Volume of the cap of height h (0 <= h <= 2r) cut from a sphere of radius r."""
    h = np.clip(h, 0.0, 2 * r)
    return math.pi * h * h * (3 * r - h) / 3.0


def ice_outside_mould(positions, radii, mould):
    """Ice volume (m^3) of the grains that pokes through the mould's floor, lid and walls
    (soft contacts of the packing stages); a curved wall is treated as locally flat."""
    pos = np.asarray(positions)
    r = np.asarray(radii)
    out = _cap_volume(r, mould["z_min"] - (pos[:, 2] - r)).sum()
    out += _cap_volume(r, pos[:, 2] + r - mould["z_max"]).sum()
    cx, cy = mould.get("centre_x", 0.0), mould.get("centre_y", 0.0)
    if mould["geometry"] == "cylinder":
        rho = np.hypot(pos[:, 0] - cx, pos[:, 1] - cy)
        out += _cap_volume(r, rho + r - mould["radius"]).sum()
    else:
        for c, half, axis in ((cx, mould["width"] / 2, 0), (cy, mould["depth"] / 2, 1)):
            out += _cap_volume(r, np.abs(pos[:, axis] - c) + r - half).sum()
    return float(out)


def measured_density(positions, radii, mould):
    """Ice inside the mould (overlaps counted once) over the mould volume (kg/m^3)."""
    height = mould["z_max"] - mould["z_min"]
    ice = grain_volume(positions, radii) - ice_outside_mould(positions, radii, mould)
    return ICE_DENSITY * ice / (mould_area(mould) * height)
