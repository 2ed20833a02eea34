"""gravifix: clean and simplify 3D scans of archaeological fragments.

Meshes are numpy arrays: ``vertices`` (n, 3) float32/float64 in the scan's units, ``faces`` (m, 3)
integer vertex indices (counter-clockwise), ``colors`` None or (n, 3)/(n, 4) uint8, ``quality``
None or (n,) float, ``vertex_properties`` / ``face_properties`` None or a dict of the other scalar
properties (normals ``nx ny nz``, ``confidence``, texture coordinates, custom fields: name -> (n,)
or (m,) array of a PLY type, int8..uint32, float32, float64), kept bit for bit by read_ply,
write_ply, clean and simplify (docs/attributes.md; the property arrays are copied). Results own
the library's arrays (no copy); inputs are copied once into the library's layout. The GIL is
released while gravifix works, so other Python threads run. Bad arrays raise ValueError; a bad
file raises PlyError / IoError (both InputError, a RuntimeError), with the C++ library's messages.
"""
import json
import re

from ._gravifix import (Cancelled, InputError, IoError, PlyError, __version__, git_revision,
                        read_ply, write_ply)
from . import _gravifix

__all__ = ["diagnose", "clean", "simplify", "run", "compare", "read_ply", "write_ply",
           "InputError", "PlyError", "IoError", "Cancelled", "__version__", "git_revision"]


def diagnose(path, intersections=False, *, faces=None):
    """Counts of a PLY file, as ``gravifix diagnose --json`` names them (docs/cli.md).

    ``intersecting_pairs`` is None unless ``intersections=True`` (exact search, slower). With
    ``faces`` given, ``path`` is instead the vertices array of a mesh in memory."""
    if faces is not None:
        return _gravifix.diagnose_mesh(path, faces, intersections)
    return _gravifix.diagnose_file(str(path), intersections)


def clean(vertices, faces, colors=None, *, max_iterations=10, join_tolerance_edges=0.25, refine=True,
          quality=None, vertex_properties=None, face_properties=None):
    """Repairs a mesh as ``gravifix clean`` does; returns (vertices, faces, colors, log).

    ``log`` is a dict: ``success``, ``remaining`` (what still fails), ``status`` (the status
    string), ``text`` (the log gravifix clean writes), ``details`` (the JSON log as a dict),
    ``filled`` (per face, 1 on faces made by filling) and ``original_vertex`` (per vertex, its
    input index, 4294967295 for a vertex made by filling), and the clean mesh's ``quality``,
    ``vertex_properties`` and ``face_properties`` (input vertices and faces keep their values;
    what cleaning made follows docs/attributes.md)."""
    v, f, c, log = _gravifix.clean(vertices, faces, colors, max_iterations, join_tolerance_edges, refine,
                                   quality, vertex_properties, face_properties)
    log["details"] = json.loads(log.pop("json"))
    return v, f, c, log


def simplify(vertices, faces, targets, colors=None, *, measure_error=True, quality=None, vertex_properties=None,
             face_properties=None):
    """Nested levels, finest first, the ones ``gravifix simplify`` writes for this mesh.

    Each level is a dict with ``vertices``, ``faces``, ``colors``, ``quality``,
    ``vertex_properties`` (each level vertex its input vertex's values), ``face_properties`` (a
    face its input face's while its corners are that face's, else 0s) and ``orig_index`` (per level
    vertex, its index in the input), ``target``, ``name`` ("100K"), ``reached``, ``repaired``,
    ``clean``, ``max_error_percent`` / ``mean_error_percent`` (of the input's diagonal; None
    with measure_error=False) and ``log``. Targets at or above the vertex count are skipped."""
    if isinstance(targets, int):
        targets = [targets]
    return _gravifix.simplify(vertices, faces, [int(t) for t in targets], colors, measure_error, quality,
                              vertex_properties, face_properties)


_SIZE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*([KMG]?)i?B?\s*$", re.IGNORECASE)


def _bytes(size):
    if isinstance(size, int):
        return size
    m = _SIZE.match(str(size))
    if not m:
        raise ValueError(f"memory_budget: {size!r} is not a size (e.g. 4G, 512M, or bytes)")
    return int(float(m.group(1)) * 1024 ** " KMG".index(m.group(2).upper() or " "))


def run(path, out_dir, memory_budget="768M", *, threads=0, targets=(1000000, 100000, 50000),
        min_vertices=50000, max_iterations=10, measure_error=True, progress=None):
    """The whole pipeline (``gravifix run``) on a PLY file, writing into ``out_dir``.

    Returns a dict: ``status``, ``clean_ok``, ``levels_ok``, ``clean_path``, ``level_paths``,
    ``log`` (SCAN.log's text), ``log_json`` (SCAN.log.jsonl as a list of dicts), ``clusters``,
    ``seconds``. ``progress``, when given, is called with a dict (stage, done, total,
    elapsed_seconds, eta_seconds, message); returning False cancels (raises Cancelled, and no
    output is left)."""
    r = _gravifix.run(str(path), str(out_dir), _bytes(memory_budget), threads, [int(t) for t in targets],
                      min_vertices, max_iterations, measure_error, progress)
    r["log_json"] = [json.loads(line) for line in r.pop("log_json_lines")]
    return r


def _mesh(x, name):
    if isinstance(x, (str, bytes)) or hasattr(x, "__fspath__"):
        m = read_ply(str(x))
        return m["vertices"], m["faces"]
    if isinstance(x, dict):
        return x["vertices"], x["faces"]
    try:
        v, f = x
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a PLY path, a dict with vertices and faces, or a (vertices, faces) pair")
    return v, f


def compare(a, b):
    """Distances between two surfaces (``gravifix compare``), A the reference.

    ``a`` and ``b`` are PLY paths, dicts with ``vertices`` and ``faces`` (as read_ply and
    simplify return), or (vertices, faces) pairs. Returns ``a_to_b`` and ``b_to_a`` (each max,
    mean, rms, samples), ``hausdorff``, ``diagonal_a`` and ``hausdorff_percent``."""
    av, af = _mesh(a, "a")
    bv, bf = _mesh(b, "b")
    return _gravifix.compare(av, af, bv, bf)
