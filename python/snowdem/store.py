"""HDF5 files (h5py): samples, results of compression tests (one file per run; a sweep is a
directory of run files), and XDMF sidecars so that ParaView opens the particle snapshots.

Every file carries `format` and `format_version` attributes and the snowdem version that wrote
it, and starts with a SHA-256 checksum of its contents (in the HDF5 user block). A file that is
not ours, truncated, damaged, or from an unknown format version is refused with an error naming
the file and the problem; writes are atomic and a failed write (disk full) names the file.
"""
import errno
import json
import os
import socket

import numpy as np

from . import _core

SAMPLE_FORMAT = "snowdem-sample"
RESULT_FORMAT = "snowdem-result"
FORMAT_VERSION = 1


class StoreError(ValueError):
    """A file that cannot be read as a snowdem file (names the file and the problem)."""


class StoreWriteError(OSError):
    """A file could not be written (disk full, no permission, ...): names the file; whatever
    was at the path before is left as it was."""


# ---------------------------------------------------------------------------------------
# atomic writes: a temporary file beside the target, fsync, rename

_TMP = ".tmp-"


def temporary_path(path):
    """The temporary file a write of `path` goes to first: host and process in its name, so that
    writers on several machines sharing a store never collide, and stale ones can be found."""
    return f"{path}{_TMP}{socket.gethostname()}-{os.getpid()}"


def write_error(path, what, e):
    return StoreWriteError(e.errno or errno.EIO, f"{path}: could not write the {what} "
                           f"({e.strerror or e}); the file was not replaced")


def _discard(tmp):
    try:
        os.remove(tmp)
    except OSError:
        pass


def atomic_write(path, write, what, mode="wb"):
    """write(f) into a temporary file, fsync it, then rename it to path. A failure (disk full)
    raises StoreWriteError naming the file and leaves the old file, if any."""
    tmp = temporary_path(path)
    try:
        with open(tmp, mode) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        _discard(tmp)
        raise write_error(path, what, e) from e
    except BaseException:
        _discard(tmp)
        raise


#: Every file starts with a 512-byte HDF5 user block holding a SHA-256 of the rest of the file:
#: a truncated or damaged file is refused before the HDF5 library parses it (measured: zeroing a
#: 512-byte block in the B-tree area of a sample or result file makes HDF5 loop for ever).
USERBLOCK = 512
CHECKSUM_MAGIC = b"snowdem-sha256 "
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def _atomic_h5(path, fill, what):
    """The same for an HDF5 file built by fill(h5py.File). The file is built in memory with its
    checksum header, then written with plain file I/O: the HDF5 library crashes (a segfault in
    H5Fflush, measured with h5py 3 / HDF5 1.14) when one of its own writes fails half-way, e.g.
    on a full disk."""
    import hashlib
    import io

    import h5py

    buf = io.BytesIO()
    with h5py.File(buf, "w", userblock_size=USERBLOCK) as f:
        fill(f)
    data = bytearray(buf.getbuffer())
    body = memoryview(data)[USERBLOCK:]
    header = CHECKSUM_MAGIC + hashlib.sha256(body).hexdigest().encode() + b" " + str(len(body)).encode() + b"\n"
    data[:len(header)] = header
    atomic_write(path, lambda out: out.write(data), what)


def rewrite_checksum(path):
    """Recompute the checksum header of a snowdem HDF5 file after editing it in place (h5py 'r+'),
    so that it is read again; files without the header are left as they are."""
    import hashlib

    with open(path, "r+b") as f:
        head = f.read(USERBLOCK)
        if not head.startswith(CHECKSUM_MAGIC):
            return False
        body = f.read()
        header = CHECKSUM_MAGIC + hashlib.sha256(body).hexdigest().encode() + b" " + str(len(body)).encode() + b"\n"
        f.seek(0)
        f.write(header + bytes(USERBLOCK - len(header)))
    return True


def verify_checksum(path):
    """Check the SHA-256 header of a snowdem HDF5 file; raise StoreError naming the file if the
    file is truncated or damaged. Files written before the header existed (HDF5 signature at
    offset 0) pass unchecked."""
    import hashlib

    size = os.path.getsize(path)
    with open(path, "rb") as f:
        head = f.read(USERBLOCK)
        if head.startswith(CHECKSUM_MAGIC):
            try:
                digest, length = head[len(CHECKSUM_MAGIC):].split(b"\n", 1)[0].split(b" ")
                length = int(length)
            except ValueError:
                raise StoreError(f"{path}: the file's checksum header is damaged") from None
            edited = ("; if it was edited on purpose outside snowdem (h5py 'r+'), "
                      "snowdem.store.rewrite_checksum(path) accepts the edit")
            if size != USERBLOCK + length:
                raise StoreError(f"{path}: the file is truncated or damaged ({size} bytes, its header says "
                                 f"{USERBLOCK + length}){edited}")
            h = hashlib.sha256()
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
            if h.hexdigest().encode() != digest:
                raise StoreError(f"{path}: the file is damaged (its contents do not match their SHA-256 "
                                 f"checksum){edited}")
            return True
        f.seek(USERBLOCK)
        if f.read(len(_HDF5_SIGNATURE)) == _HDF5_SIGNATURE and not head.startswith(_HDF5_SIGNATURE):
            raise StoreError(f"{path}: the file's checksum header is damaged")
    return False


def remove_stale_temporaries(directory):
    """Delete temporary files in `directory` left by writers on this host that no longer run
    (a killed sweep or test); returns their names. Others' temporaries are left alone."""
    host = socket.gethostname()
    removed = []
    try:
        names = os.listdir(directory)
    except OSError:
        return removed
    for name in names:
        if _TMP not in name:
            continue
        tag = name.rsplit(_TMP, 1)[1]
        h, _, pid = tag.rpartition("-")
        if h != host or not pid.isdigit() or _alive(int(pid)):
            continue
        try:
            os.remove(os.path.join(directory, name))
            removed.append(name)
        except OSError:
            pass
    return removed


def _alive(pid):
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return not _zombie(pid)


def _zombie(pid):
    """A killed process its parent has not reaped yet (Linux /proc): it writes nothing more. The
    workers of a sweep killed with its process group stay zombies until init reaps them, and
    their temporaries were kept as a live writer's (tests/test_reliability.py, sigkills)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rpartition(")")[2].split()[0] == "Z"
    except (OSError, IndexError):
        return False


def _json(obj):
    return json.dumps(obj, default=lambda o: o.item() if hasattr(o, "item") else str(o), sort_keys=True)


def save_sample(sample, path):
    """Write a Sample (grains, bonds, mould, spec, measured info, version) to HDF5, atomically:
    the data go to a temporary file that replaces `path` only once complete. The arrays carry
    Fletcher-32 checksums, so a damaged file is refused when read."""
    path = os.fspath(path)

    def fill(f):
        f.attrs["format"] = SAMPLE_FORMAT
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["snowdem_version"] = _core.__version__
        _dataset(f, "positions", np.asarray(sample.positions))
        _dataset(f, "radii", np.asarray(sample.radii))
        _dataset(f, "bonds", np.asarray(sample.bonds, dtype=np.int64).reshape(-1, 2))
        _dataset(f, "bond_radii", np.asarray(sample.bond_radii))
        f.attrs["mould"] = _json(getattr(sample, "mould", {}))
        spec = getattr(sample, "spec", None)
        f.attrs["spec"] = _json(spec.to_dict() if spec is not None else None)
        f.attrs["info"] = _json(getattr(sample, "info", {}))

    _atomic_h5(path, fill, "sample file")


def _dataset(group, name, data):
    kw = {"compression": "gzip", "fletcher32": True} if np.asarray(data).size else {}
    return group.create_dataset(name, data=data, **kw)


def _file_version(path):
    import h5py

    try:
        with h5py.File(path, "r") as f:
            v = f.attrs.get("snowdem_version")
            return v.decode() if isinstance(v, bytes) else str(v)
    except Exception:  # noqa: BLE001
        return "?"


def _open(path, fmt_expected, kind):
    """Open a snowdem HDF5 file of the given format, or raise naming the file and the problem."""
    import h5py

    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    if os.path.isdir(path):
        raise StoreError(f"{path}: is a directory, not a snowdem {kind} file")
    verify_checksum(path)
    try:
        f = h5py.File(path, "r")
    except Exception as e:  # noqa: BLE001 - OSError mostly; anything else is a damaged file too
        size = os.path.getsize(path)
        raise StoreError(f"{path}: not a readable HDF5 file ({size} bytes; truncated or not HDF5: {e})") from None
    try:
        fmt = f.attrs.get("format")
        fmt = fmt.decode() if isinstance(fmt, bytes) else fmt
        if fmt != fmt_expected:
            raise StoreError(f"{path}: not a snowdem {kind} file (format attribute {fmt!r}, expected {fmt_expected!r})")
        try:
            ver = int(f.attrs.get("format_version", -1))
        except (TypeError, ValueError):
            ver = -1
        if ver != FORMAT_VERSION:
            raise StoreError(f"{path}: {kind} format version {ver} (written by snowdem "
                             f"{f.attrs.get('snowdem_version', '?')}) is not supported by snowdem "
                             f"{_core.__version__}, which reads version {FORMAT_VERSION}")
    except StoreError:
        f.close()
        raise
    except Exception as e:  # noqa: BLE001 - damaged attribute storage
        f.close()
        raise StoreError(f"{path}: the {kind} file is damaged ({type(e).__name__}: {e})") from None
    return f


def load_sample(path):
    """Read a Sample written by save_sample."""
    import h5py

    from .sample import Sample, SampleSpec

    path = os.fspath(path)
    with _open(path, SAMPLE_FORMAT, "sample") as f:
        try:
            pos = f["positions"][()]
            radii = f["radii"][()]
            bonds = f["bonds"][()]
            bond_radii = f["bond_radii"][()]
            mould = json.loads(f.attrs["mould"])
            spec_d = json.loads(f.attrs["spec"])
            info = json.loads(f.attrs["info"])
        except Exception as e:  # noqa: BLE001 - h5py raises many kinds on damaged files
            raise StoreError(f"{path}: the sample file is damaged or incomplete ({type(e).__name__}: {e})") from None
    try:
        spec = SampleSpec.from_dict(spec_d) if spec_d else None
        if spec is not None:
            spec.validate()
        if np.ndim(bonds) != 2 and np.size(bonds) == 0:
            bonds = np.zeros((0, 2), np.int64)
        return Sample(pos, radii, bonds if len(bonds) else None, bond_radii if len(bonds) else None,
                      spec=spec, mould=mould or None, info=info)
    except (TypeError, ValueError) as e:
        # e.g. a SampleSpec field this version does not know: written by another snowdem
        raise StoreError(f"{path}: the sample file (written by snowdem {_file_version(path)}) cannot be read by "
                         f"snowdem {_core.__version__}: {e}") from None


# ---------------------------------------------------------------------------------------
# results

def save_result(result, path, xdmf=True):
    """Write a CompressionResult to its own HDF5 file (atomically: a crash leaves either the old
    file or the complete new one), with an XDMF sidecar for its snapshots. Arrays carry
    Fletcher-32 checksums. A failed write (disk full) raises StoreWriteError naming the file."""
    path = os.fspath(path)

    def fill(f):
        f.attrs["format"] = RESULT_FORMAT
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["snowdem_version"] = _core.__version__
        f.attrs["settings"] = _json(result.settings)
        f.attrs["derived"] = _json(result.summary())
        f.attrs["peak_stress"] = result.peak_stress
        f.attrs["peak_strain"] = result.peak_strain
        f.attrs["wall_time"] = result.wall_time
        g = f.create_group("series")
        for k, v in result.series.items():
            _dataset(g, k, np.asarray(v))
        sg = f.create_group("snapshots")
        for n, snap in enumerate(result.snapshots):
            h = sg.create_group(f"{n:04d}")
            h.attrs["strain"] = snap["strain"]
            for k in ("positions", "radii", "velocities", "bond_pairs", "bond_normal_stress", "bond_intact",
                      "bond_radius", "bond_broken_at"):
                if k in snap:  # bond_broken_at: time of failure, -1 while intact (newer results only)
                    _dataset(h, k, np.asarray(snap[k]))

    _atomic_h5(path, fill, "result file")
    if xdmf and result.snapshots:
        write_xdmf(path)


def load_result(path):
    """Read a CompressionResult written by save_result."""
    import h5py

    from .result import SERIES, CompressionResult

    path = os.fspath(path)
    with _open(path, RESULT_FORMAT, "result") as f:
        try:
            settings = json.loads(f.attrs["settings"])
            series = {k: f["series"][k][()] for k in f["series"]}
            snaps = []
            for name in sorted(f["snapshots"]):
                h = f["snapshots"][name]
                snap = {k: h[k][()] for k in h}
                snap["strain"] = float(h.attrs["strain"])
                snaps.append(snap)
            missing = [k for k in SERIES if k not in series]
            if missing or not isinstance(settings, dict):
                raise KeyError(f"series {', '.join(missing)}" if missing else "settings")
            return CompressionResult(series=series, settings=settings, peak_stress=float(f.attrs["peak_stress"]),
                                     peak_strain=float(f.attrs["peak_strain"]), snapshots=snaps,
                                     wall_time=float(f.attrs["wall_time"]))
        except Exception as e:  # noqa: BLE001 - h5py raises many kinds on damaged files
            raise StoreError(f"{path}: the result file is damaged or incomplete ({type(e).__name__}: {e})") from None


def load(path):
    """A result file -> CompressionResult; a sample file -> Sample; a sweep directory -> the
    sweep's DataFrame (one row a run) with the results in its 'result' column."""
    import h5py

    path = os.fspath(path)
    if os.path.isdir(path):
        from .sweep import load_sweep

        return load_sweep(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    verify_checksum(path)
    try:
        with h5py.File(path, "r") as f:
            fmt = f.attrs.get("format")
            fmt = fmt.decode() if isinstance(fmt, bytes) else fmt
    except Exception as e:  # noqa: BLE001
        raise StoreError(f"{path}: not a readable HDF5 file ({os.path.getsize(path)} bytes; truncated or not "
                         f"HDF5: {e})") from None
    if fmt == SAMPLE_FORMAT:
        return load_sample(path)
    if fmt == RESULT_FORMAT:
        return load_result(path)
    raise StoreError(f"{path}: not a snowdem file (format attribute {fmt!r})")


def write_xdmf(path):
    """XDMF sidecar (path with .xmf) for the snapshots of a result file: per snapshot, grains as
    points with radius and velocity, and bonds as lines with their normal stress and state.
    ParaView opens the .xmf; the data stay in the HDF5 file."""
    import h5py

    base = os.path.basename(path)
    parts = ['<?xml version="1.0" ?>', '<Xdmf Version="3.0">', '<Domain>',
             '<Grid Name="snapshots" GridType="Collection" CollectionType="Temporal">']
    with h5py.File(path, "r") as f:
        for name in sorted(f["snapshots"]):
            h = f["snapshots"][name]
            n = h["positions"].shape[0]
            nb = h["bond_pairs"].shape[0]
            strain = float(h.attrs["strain"])
            loc = f"{base}:/snapshots/{name}"
            parts.append(f'<Grid Name="step{name}" GridType="Collection" CollectionType="Spatial">')
            parts.append(f'<Time Value="{strain:.6g}"/>')
            parts.append(f'<Grid Name="grains" GridType="Uniform"><Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>'
                         f'<Geometry GeometryType="XYZ"><DataItem Dimensions="{n} 3" NumberType="Float" Precision="8" '
                         f'Format="HDF">{loc}/positions</DataItem></Geometry>'
                         f'<Attribute Name="radius" Center="Node"><DataItem Dimensions="{n}" NumberType="Float" '
                         f'Precision="8" Format="HDF">{loc}/radii</DataItem></Attribute>'
                         f'<Attribute Name="velocity" AttributeType="Vector" Center="Node"><DataItem Dimensions="{n} 3" '
                         f'NumberType="Float" Precision="8" Format="HDF">{loc}/velocities</DataItem></Attribute></Grid>')
            if nb:
                parts.append(f'<Grid Name="bonds" GridType="Uniform"><Topology TopologyType="Polyline" NodesPerElement="2" '
                             f'NumberOfElements="{nb}"><DataItem Dimensions="{nb} 2" NumberType="Int" Precision="8" '
                             f'Format="HDF">{loc}/bond_pairs</DataItem></Topology>'
                             f'<Geometry GeometryType="XYZ"><DataItem Dimensions="{n} 3" NumberType="Float" Precision="8" '
                             f'Format="HDF">{loc}/positions</DataItem></Geometry>'
                             f'<Attribute Name="normal_stress" Center="Cell"><DataItem Dimensions="{nb}" NumberType="Float" '
                             f'Precision="8" Format="HDF">{loc}/bond_normal_stress</DataItem></Attribute>'
                             f'<Attribute Name="intact" Center="Cell"><DataItem Dimensions="{nb}" NumberType="Int" '
                             f'Precision="4" Format="HDF">{loc}/bond_intact</DataItem></Attribute></Grid>')
            parts.append('</Grid>')
    parts += ['</Grid>', '</Domain>', '</Xdmf>']
    xmf = os.path.splitext(path)[0] + ".xmf"
    text = ("\n".join(parts) + "\n").encode()
    atomic_write(xmf, lambda out: out.write(text), "XDMF sidecar")
    return xmf
