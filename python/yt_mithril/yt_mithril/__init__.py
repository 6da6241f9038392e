"""yt frontend for Mithril snapshots.

Mithril writes its snapshots in the GADGET-4 HDF5 layout, which yt's `gadget_hdf5` frontend
reads; that frontend, though, takes no units from the file (it assumes kpc, 1e10 M_sun and
km/s), puts the box at [0, BoxSize]^3, periodic, and assumes the cubic spline kernel. A Mithril
snapshot says all of these in the file: the `Units` group, `Header/BoxMin`, `BoxMax` and
`Periodic`, and the `Kernel` of `PartType0/SmoothingLength` (which holds the kernel's support
radius, the GADGET convention). `MithrilDataset` is the GADGET frontend with those read from
the file, picked by `yt.load` for any file with a `Code` group whose `Name` is "Mithril".
Keyword arguments given to `yt.load` (`unit_base`, `bounding_box`, `kernel_name`) still win.
"""

import h5py
import numpy as np
from yt.frontends.gadget.data_structures import GadgetHDF5Dataset

# Mithril's kernel names (hydro.kernel) and yt's for the same functions of r / H.
KERNELS = {
    "m4": "cubic",
    "quintic": "quintic",
    "wendland_c2": "wendland2",
    "wendland_c4": "wendland4",
    "wendland_c6": "wendland6",
}


def _text(value):
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def is_mithril(filename):
    """Whether `filename` is an HDF5 file written by Mithril."""
    try:
        with h5py.File(filename, "r") as f:
            return "Code" in f and _text(f["Code"].attrs.get("Name", b"")) == "Mithril"
    except Exception:
        return False


def _file_settings(filename):
    """unit_base, bounding_box, kernel_name and periodicity as the file states them."""
    with h5py.File(filename, "r") as f:
        units = f["Units"].attrs
        unit_base = {
            "UnitLength_in_cm": float(units["UnitLength_in_cm"]),
            "UnitMass_in_g": float(units["UnitMass_in_g"]),
            "UnitVelocity_in_cm_per_s": float(units["UnitVelocity_in_cm_per_s"]),
        }
        header = f["Header"].attrs
        lo = np.array(header["BoxMin"], dtype="float64")
        hi = np.array(header["BoxMax"], dtype="float64")
        periodic = tuple(bool(p) for p in header["Periodic"])
        dims = int(header["Dimension"])
        kernel = "cubic"
        reach = 0.0
        if "PartType0" in f and "SmoothingLength" in f["PartType0"]:
            ds = f["PartType0/SmoothingLength"]
            kernel = KERNELS.get(_text(ds.attrs.get("Kernel", b"m4")), "cubic")
            if ds.shape[0] > 0:
                reach = float(np.max(ds[...]))
    width = float(np.max(hi - lo)) if np.any(hi > lo) else 1.0
    for k in range(3):
        if k >= dims or hi[k] <= lo[k]:
            # An axis the run does not have: a slab of the box's width around it, so that
            # yt's domain has a volume; it is not periodic.
            centre = 0.5 * (lo[k] + hi[k])
            lo[k], hi[k] = centre - 0.5 * width, centre + 0.5 * width
        elif not periodic[k]:
            # Open axes end at the particles' bounding box: widen by the largest kernel
            # support so that no particle's kernel is cut at the domain's edge.
            lo[k] -= reach
            hi[k] += reach
    periodicity = tuple(periodic[k] if k < dims else False for k in range(3))
    return unit_base, np.stack([lo, hi], axis=1), kernel, periodicity


class MithrilDataset(GadgetHDF5Dataset):
    """A Mithril snapshot: the GADGET-4 layout with units, box, periodicity and kernel read
    from the file."""

    _load_requirements = ["h5py"]

    def __init__(self, filename, unit_base=None, kernel_name=None, **kwargs):
        file_units, file_box, file_kernel, periodicity = _file_settings(filename)
        self._mithril_box = file_box
        self._mithril_periodicity = periodicity
        super().__init__(
            filename,
            unit_base=unit_base if unit_base is not None else file_units,
            kernel_name=kernel_name if kernel_name is not None else file_kernel,
            **kwargs,
        )

    def _parse_parameter_file(self):
        super()._parse_parameter_file()
        # The domain and periodicity of the file, unless a bounding_box was given to yt.load
        # (then yt's rule holds: that box, not periodic).
        if not getattr(self, "_domain_override", False):
            self.domain_left_edge = self._mithril_box[:, 0].copy()
            self.domain_right_edge = self._mithril_box[:, 1].copy()
            self._periodicity = self._mithril_periodicity

    @classmethod
    def _is_valid(cls, filename, *args, **kwargs):
        if cls._missing_load_requirements():
            return False
        return is_mithril(filename)
