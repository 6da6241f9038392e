#!/usr/bin/env python3
"""Check that a Mithril snapshot reads correctly with h5py and yt.

    check_snapshot.py SNAPSHOT --count N [--dims D]

First with h5py: the gas particle count, the shape of PartType0/Coordinates (N x 3, zero beyond
D dimensions), finite positions, positive densities, true-scalar header values. Then with yt:
plain `yt.load(SNAPSHOT)` must pick yt's Gadget HDF5 frontend (GadgetHDF5Dataset), and yt's
particle positions, gas densities, masses, ids and time must match the h5py values (count exact,
values to 1e-12 relative). Finally the snapshot is loaded again with the bounding box from the
header, and a region covering that box must hold every particle. Prints a one-line summary and
exits non-zero on any mismatch.

What yt needs (found with yt 4.4.3, numpy 2.4, h5py 3.16):
- Plain yt.load works on every Mithril snapshot, whatever the box: the file has the GADGET
  groups yt looks for (Header, PartType0) and none that make it pick another frontend (no
  Header/Code = "SWIFT", no Constants group), header scalars are true scalars and strings are
  fixed-length. All particles and fields are read whatever their coordinates.
- yt's GADGET frontend has no notion of a box origin: it takes the domain to be
  [0, BoxSize]^3, periodic on every axis. For a cubic box of side BoxSize that is the same
  periodic domain shifted, so selections agree; for a box that does not start at the origin
  (a shock tube on [-0.5, 0.5]) plots and region selections need
  yt.load(f, bounding_box=[[BoxMin[k], BoxMax[k]] for k in range(3)]).
- In 1D and 2D the unused axes have zero extent (BoxMin = BoxMax = 0), and a bounding box
  with a zero-width axis makes yt fail with ZeroDivisionError; such axes must be padded (this
  script uses [-BoxSize/2, BoxSize/2]). Plain yt.load, using [0, BoxSize]^3, is fine.
- Writing BoxSize = 0 to make yt infer the domain from the particles is no way out: yt then
  uses 1.05 * (min, max) of the positions, which cuts off particles when the minimum is
  positive and gives zero-width axes in 1D and 2D.
- Strings must be fixed-length: a variable-length Header/Code makes yt's frontend detection
  fail (AttributeError: 'str' object has no attribute 'decode'). Length-1 array header values
  (Time = [t]) were tolerated by this yt, which reduces them to scalars; Mithril writes true
  scalars anyway, as other readers and other yt/numpy versions are stricter.
- Parameters-group attributes are merged into yt's parameter dictionary; length-1 arrays there
  (such as boundary.box_min = [-0.5] in 1D) are reduced to scalars by yt without trouble.
"""

import argparse
import sys

import numpy as np

RTOL = 1e-12


class CheckFailed(Exception):
    pass


def check(cond, msg):
    if not cond:
        raise CheckFailed(msg)


def check_close(name, got, want):
    got = np.asarray(got, dtype="float64")
    want = np.asarray(want, dtype="float64")
    check(got.shape == want.shape, f"{name}: yt gives shape {got.shape}, h5py {want.shape}")
    scale = np.maximum(np.abs(want), np.finfo("float64").tiny)
    err = np.abs(got - want) / scale
    # Exact zeros (padding axes) must stay exact.
    bad = (err > RTOL) & ~((got == 0) & (want == 0))
    check(
        not bad.any(),
        f"{name}: {bad.sum()} values differ from h5py by more than {RTOL:g} relative "
        f"(worst {err.max():.3e})",
    )


def read_with_h5py(path, count, dims):
    import h5py

    with h5py.File(path, "r") as f:
        check("Header" in f, "no Header group")
        check("PartType0" in f, "no PartType0 group")
        check("Constants" not in f, "a Constants group is present (makes yt guess OWLS)")
        hdr = f["Header"].attrs
        check("Code" not in hdr or hdr["Code"] != b"SWIFT", "Header/Code is SWIFT")
        for name in ("Time", "BoxSize", "Redshift", "Dimension", "NumFilesPerSnapshot"):
            check(name in hdr, f"Header/{name} missing")
            shape = f["Header"].attrs.get_id(name).shape
            check(shape == (), f"Header/{name} has shape {shape}, expected a true scalar")
        for name in ("NumPart_ThisFile", "NumPart_Total", "MassTable"):
            check(np.shape(hdr[name]) == (6,), f"Header/{name} is not an array of 6")
        n_header = int(hdr["NumPart_ThisFile"][0])
        check(n_header == count, f"Header/NumPart_ThisFile[0] = {n_header}, expected {count}")
        dimension = int(hdr["Dimension"])
        if dims is not None:
            check(dimension == dims, f"Header/Dimension = {dimension}, expected {dims}")

        gas = f["PartType0"]
        pos = gas["Coordinates"][:]
        check(pos.shape == (count, 3), f"Coordinates shape {pos.shape}, expected ({count}, 3)")
        check(np.isfinite(pos).all(), "Coordinates has non-finite values")
        check((pos[:, dimension:] == 0).all(), f"Coordinates beyond {dimension}D are not zero")
        rho = gas["Density"][:]
        check(rho.shape == (count,), f"Density shape {rho.shape}, expected ({count},)")
        check((rho > 0).all(), f"{(~(rho > 0)).sum()} densities are not positive")
        data = {
            "pos": pos,
            "rho": rho,
            "mass": gas["Masses"][:],
            "ids": gas["ParticleIDs"][:],
            "time": float(hdr["Time"]),
            "box_size": float(hdr["BoxSize"]),
            "box_min": np.asarray(hdr.get("BoxMin", np.zeros(3)), dtype="float64"),
            "box_max": np.asarray(hdr.get("BoxMax", np.full(3, float(hdr["BoxSize"]))), dtype="float64"),
            "dimension": dimension,
        }
    return data


def bounding_box(data):
    """The header box for yt, with zero-width (unused) axes padded to [-BoxSize/2, BoxSize/2]."""
    lo, hi = data["box_min"].copy(), data["box_max"].copy()
    width = max(data["box_size"], float((hi - lo).max()), 1.0e-300)
    for k in range(3):
        if not hi[k] > lo[k]:
            lo[k], hi[k] = -0.5 * width, 0.5 * width
    return np.stack([lo, hi], axis=1)


def check_with_yt(path, data):
    import yt

    yt.set_log_level(40)  # errors only: keep the output to the summary line
    ds = yt.load(path)
    cls = type(ds).__name__
    check(
        cls == "MithrilDataset" and ds.dataset_type == "gadget_hdf5",
        f"yt identified the file as {cls} ({ds.dataset_type}), expected MithrilDataset "
        "(python/yt_mithril, installed by scripts/setup)",
    )
    pos = ds.r["PartType0", "particle_position"].to("code_length").d
    count = data["pos"].shape[0]
    check(len(pos) == count, f"yt reads {len(pos)} gas particles, h5py {count}")
    check_close("particle_position", pos, data["pos"])
    rho = ds.r["gas", "density"].to("code_mass/code_length**3").d
    check_close("gas density", rho, data["rho"])
    mass = ds.r["PartType0", "particle_mass"].to("code_mass").d
    check_close("particle_mass", mass, data["mass"])
    ids = ds.r["PartType0", "particle_index"].d.astype("uint64")
    check(np.array_equal(ids, data["ids"]), "particle_index differs from ParticleIDs")
    check_close("current_time", float(ds.current_time.to("code_time")), data["time"])

    # With no arguments the domain is the simulation box (widened on open axes), and a region
    # covering it holds every particle.
    lo, hi = ds.domain_left_edge.to("code_length").d, ds.domain_right_edge.to("code_length").d
    for k in range(data["dimension"]):
        check(
            lo[k] <= data["box_min"][k] and hi[k] >= data["box_max"][k],
            f"yt's domain [{lo[k]}, {hi[k]}] on axis {k} does not hold the box "
            f"[{data['box_min'][k]}, {data['box_max'][k]}]",
        )
    region = ds.region(ds.domain_center, ds.domain_left_edge, ds.domain_right_edge)
    n_region = len(region["PartType0", "particle_mass"])
    check(n_region == count, f"region over yt's domain holds {n_region} particles, expected {count}")

    # With the header's bounding box given explicitly the domain is that box, and a region
    # covering it holds every particle.
    bbox = bounding_box(data)
    ds_box = yt.load(path, bounding_box=bbox)
    check_close("domain_left_edge", ds_box.domain_left_edge.to("code_length").d, bbox[:, 0])
    check_close("domain_right_edge", ds_box.domain_right_edge.to("code_length").d, bbox[:, 1])
    region = ds_box.region(ds_box.domain_center, ds_box.domain_left_edge, ds_box.domain_right_edge)
    n_region = len(region["PartType0", "particle_mass"])
    check(n_region == count, f"region over the bounding box holds {n_region} particles, expected {count}")
    return ds, cls


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("snapshot")
    parser.add_argument("--count", type=int, required=True, help="expected number of gas particles")
    parser.add_argument("--dims", type=int, choices=(1, 2, 3), help="expected Header/Dimension")
    args = parser.parse_args(argv)
    try:
        data = read_with_h5py(args.snapshot, args.count, args.dims)
        ds, cls = check_with_yt(args.snapshot, data)
    except CheckFailed as e:
        print(f"check_snapshot: FAIL {args.snapshot}: {e}", file=sys.stderr)
        return 1
    except Exception as e:  # a reader crashing is a failure too, with its own words
        print(f"check_snapshot: FAIL {args.snapshot}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    rho = data["rho"]
    print(
        f"check_snapshot: OK {args.snapshot}: {cls}, {len(rho)} gas particles, "
        f"{data['dimension']}D, t = {data['time']:g}, density {rho.min():.6g}..{rho.max():.6g}, "
        f"h5py and yt agree to {RTOL:g}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
