"""The Python module: array round trips, the same levels as the CLI bit for bit, errors for bad
arrays (ValueError, never a crash), the GIL released during work, run and compare."""
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import gravifix

GRAVIFIX = os.environ.get("GRAVIFIX_BINARY", "gravifix")


def cli(*args):
    subprocess.run([GRAVIFIX, *map(str, args)], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    d = tmp_path_factory.mktemp("sample")
    path = d / "s.ply"
    cli("sample", path, "--faces", 40000)
    return path


@pytest.fixture(scope="module")
def cleaned(sample):
    m = gravifix.read_ply(sample)
    return gravifix.clean(m["vertices"], m["faces"], m["colors"])


def grid(n):
    y, x = np.mgrid[0:n + 1, 0:n + 1]
    v = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1).astype(np.float64)
    a = (np.arange(n)[None, :] + (n + 1) * np.arange(n)[:, None]).ravel()
    f = np.concatenate([np.stack([a, a + 1, a + n + 2], 1), np.stack([a, a + n + 2, a + n + 1], 1)])
    return v, f


def test_read_write_round_trip(tmp_path, sample):
    m = gravifix.read_ply(sample)
    assert m["vertices"].dtype == np.float64 and m["vertices"].shape[1] == 3
    assert m["faces"].dtype == np.uint32 and m["faces"].shape[1] == 3
    assert m["colors"].dtype == np.uint8 and m["colors"].shape == (len(m["vertices"]), 4)
    assert m["vertices"].flags.owndata is False  # a view of the library's array, not a copy
    out = tmp_path / "back.ply"
    gravifix.write_ply(out, m["vertices"], m["faces"], m["colors"])
    back = gravifix.read_ply(out)
    for k in ("vertices", "faces", "colors"):
        assert np.array_equal(back[k], m[k]), k
    # float32, int64 and rgb input give the same file content.
    gravifix.write_ply(out, m["vertices"].astype(np.float32), m["faces"].astype(np.int64), m["colors"][:, :3])
    again = gravifix.read_ply(out)
    assert np.array_equal(again["vertices"], m["vertices"])
    assert np.array_equal(again["faces"], m["faces"])
    assert np.array_equal(again["colors"][:, :3], m["colors"][:, :3])
    assert (again["colors"][:, 3] == 255).all()
    # Non-contiguous input is accepted.
    vt = np.asfortranarray(m["vertices"])
    gravifix.write_ply(out, vt, m["faces"][:, :])
    assert np.array_equal(gravifix.read_ply(out)["vertices"], m["vertices"])


def test_diagnose(sample):
    d = gravifix.diagnose(sample)
    assert d["faces"] > 30000 and d["needs_cleaning"] is True and d["intersecting_pairs"] is None
    assert gravifix.diagnose(sample, intersections=True)["intersecting_pairs"] >= 0
    m = gravifix.read_ply(sample)
    a = gravifix.diagnose(m["vertices"], True, faces=m["faces"])
    f = gravifix.diagnose(sample, True)
    for k in ("shells", "nonmanifold_edges", "degenerate_faces", "duplicate_faces", "intersecting_pairs"):
        assert a[k] == f[k], k


def test_clean(tmp_path, cleaned):
    v, f, c, log = cleaned
    assert log["success"] and log["remaining"] == []
    assert log["status"].startswith("GFX1")
    assert log["details"]["success"] is True
    assert len(log["filled"]) == len(f) and len(log["original_vertex"]) == len(v)
    assert v.dtype == np.float64 and f.dtype == np.uint32 and c.shape == (len(v), 4)
    out = tmp_path / "c.ply"
    gravifix.write_ply(out, v, f, c)
    d = gravifix.diagnose(out, intersections=True)
    assert d["needs_cleaning"] is False and d["intersecting_pairs"] == 0 and d["nonmanifold_edges"] == 0


def test_simplify_equals_cli_bit_for_bit(tmp_path, cleaned):
    v, f, c, _ = cleaned
    clean_ply = tmp_path / "s_clean.ply"
    gravifix.write_ply(clean_ply, v, f, c)
    cli("simplify", clean_ply, "--targets", "8000,2000", "--min-vertices", 1)
    m = gravifix.read_ply(clean_ply)  # the file's float coordinates, as the CLI read them
    levels = gravifix.simplify(m["vertices"], m["faces"], [8000, 2000], m["colors"])
    assert [l["name"] for l in levels] == ["8K", "2K"]
    for l in levels:
        ref = gravifix.read_ply(tmp_path / f"s_{l['name']}.ply")
        for k in ("vertices", "faces", "colors"):
            assert np.array_equal(ref[k], l[k]), (l["name"], k)
        assert l["orig_index"].dtype == np.uint32 and len(l["orig_index"]) == len(l["vertices"])
        assert np.array_equal(m["vertices"][l["orig_index"]], l["vertices"])
        assert np.array_equal(m["colors"][l["orig_index"]], l["colors"])
        assert l["clean"] and l["max_error_percent"] > 0
    # Nested: the coarse level's vertices are vertices of the fine one.
    assert set(levels[1]["orig_index"]) <= set(levels[0]["orig_index"])


def test_bad_arrays_raise_value_error():
    v, f = grid(4)
    cases = [
        (v[:, :2], f, "shape"),
        (v.astype(np.int32), f, "float32 or float64"),
        (v, f.astype(np.float64), "integer"),
        (v, f[:, :2], "shape"),
        (v, np.where(f == 3, 999, f), "uses vertex 999"),
        (v, np.where(f == 3, -1, f), "uses vertex -1"),
        ([[0, 0, 0]], f, "numpy array"),
    ]
    for vv, ff, msg in cases:
        with pytest.raises(ValueError, match=msg):
            gravifix.simplify(vv, ff, [10])
        with pytest.raises(ValueError, match=msg):
            gravifix.clean(vv, ff)
    nan = v.copy()
    nan[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        gravifix.simplify(nan, f, [10])
    with pytest.raises(ValueError, match="colors"):
        gravifix.simplify(v, f, [10], colors=np.zeros((len(v), 4), np.float32))
    with pytest.raises(ValueError, match="colors"):
        gravifix.simplify(v, f, [10], colors=np.zeros((len(v) - 1, 4), np.uint8))
    with pytest.raises(ValueError, match="no faces"):
        gravifix.simplify(v, np.zeros((0, 3), np.int64), [10])


def test_file_errors_carry_the_library_message(tmp_path):
    with pytest.raises(gravifix.IoError, match="missing.ply"):
        gravifix.diagnose(tmp_path / "missing.ply")
    bad = tmp_path / "bad.ply"
    bad.write_text("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\nzz\n")
    with pytest.raises(gravifix.PlyError, match="bad.ply"):
        gravifix.read_ply(bad)
    assert issubclass(gravifix.PlyError, gravifix.InputError)


def test_gil_is_released_during_work():
    v, f = grid(300)  # 180K faces: long enough for the other thread to run many times
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    try:
        t0 = time.perf_counter()
        gravifix.simplify(v, f, [2000], measure_error=False)
        t1 = time.perf_counter()
    finally:
        stop.set()
        t.join()
    during = [x for x in ticks if t0 < x < t1]
    assert t1 - t0 > 0.05
    assert len(during) >= 10, (len(during), t1 - t0)


def test_run_and_compare(tmp_path, sample):
    stages = []
    r = gravifix.run(sample, tmp_path / "out", memory_budget="256M", targets=[5000], min_vertices=1000,
                     progress=lambda p: stages.append(p["stage"]))
    assert r["clean_ok"] and r["status"].startswith("GFX1")
    assert os.path.exists(r["clean_path"]) and len(r["level_paths"]) == 1
    assert r["log_json"][0]["routine"] == "map" and "clusters" in stages and stages[-1] == "log"
    c = gravifix.compare(r["clean_path"], r["level_paths"][0])
    assert c["hausdorff"] > 0 and c["a_to_b"]["samples"] > 0
    same = gravifix.compare(r["clean_path"], gravifix.read_ply(r["clean_path"]))
    assert same["hausdorff"] <= 1e-12 * same["diagonal_a"]  # a few ulps at face centroids


def test_run_cancel_and_callback_errors(tmp_path, sample):
    out = tmp_path / "cancelled"
    with pytest.raises(gravifix.Cancelled):
        gravifix.run(sample, out, progress=lambda p: p["stage"] != "clusters")
    assert not out.exists() or list(out.iterdir()) == []

    def boom(p):
        raise KeyError("from the callback")

    with pytest.raises(KeyError, match="from the callback"):
        gravifix.run(sample, tmp_path / "boom", progress=boom)
    with pytest.raises(ValueError, match="not a size"):
        gravifix.run(sample, tmp_path / "x", memory_budget="lots")


def bump_grid(n):
    v, f = grid(n)
    r2 = (v[:, 0] - n / 2) ** 2 + (v[:, 1] - n / 2) ** 2
    v[:, 2] = 0.2 * n * np.exp(-r2 / (n * n / 10))
    return v, f


def properties(v, f):
    """Vertex and face properties of several PLY types, each value naming its item."""
    nv, nf = len(v), len(f)
    normals = np.zeros((nv, 3), np.float32)
    normals[:, 2] = 1
    vp = {"nx": normals[:, 0], "ny": normals[:, 1], "nz": normals[:, 2],  # non-contiguous columns
          "confidence": 1.0 / (1.0 + np.arange(nv, dtype=np.float64)),
          "segment": (np.arange(nv) + 7).astype(">u2"),  # big-endian input: stored as the value
          "flag": (np.arange(nv) % 3).astype(np.int8)}
    fp = {"region": (np.arange(nf) - 300).astype(np.int16), "weight": 0.25 * (1 + np.arange(nf, dtype=np.float32))}
    return vp, fp


def test_properties_round_trip_clean_and_simplify(tmp_path):
    v, f = bump_grid(40)
    vp, fp = properties(v, f)
    quality = np.linspace(0, 1, len(v))
    out = tmp_path / "p.ply"
    gravifix.write_ply(out, v, f, quality=quality, vertex_properties=vp, face_properties=fp)
    back = gravifix.read_ply(out)
    assert list(back["vertex_properties"]) == list(vp)
    for k, a in vp.items():
        got = back["vertex_properties"][k]
        assert got.dtype == a.dtype.newbyteorder("=") and np.array_equal(got, a), k
    assert list(back["face_properties"]) == list(fp)
    for k, a in fp.items():
        assert back["face_properties"][k].dtype == a.dtype and np.array_equal(back["face_properties"][k], a), k
    assert back["quality"].dtype == np.float32 and np.array_equal(back["quality"], quality.astype(np.float32))

    # clean: each vertex keeps its input vertex's values (a grid needs no repair).
    cv, cf, _, log = gravifix.clean(v, f, quality=quality, vertex_properties=vp, face_properties=fp)
    o = log["original_vertex"]
    for k, a in vp.items():
        assert np.array_equal(log["vertex_properties"][k], a[o]), k
    src = np.rint(log["face_properties"]["weight"] / 0.25).astype(np.int64) - 1
    assert len(cf) == len(f) and (src >= 0).all()
    assert np.array_equal(np.sort(o[cf], axis=1), np.sort(f[src], axis=1))
    assert np.array_equal(log["face_properties"]["region"], fp["region"][src])

    # simplify: level vertices carry their input vertex's values; a face keeps its record while its
    # corners are its input face's, else 0s.
    levels = gravifix.simplify(v, f, [400], measure_error=False, vertex_properties=vp, face_properties=fp)
    lv = levels[0]
    oi = lv["orig_index"]
    for k, a in vp.items():
        assert np.array_equal(lv["vertex_properties"][k], a[oi]), k
    w = lv["face_properties"]["weight"]
    kept = w != 0
    assert 0 < kept.sum() < len(w)
    src = np.rint(w[kept] / 0.25).astype(np.int64) - 1
    assert np.array_equal(np.sort(oi[lv["faces"][kept]], axis=1), np.sort(f[src], axis=1))
    assert np.array_equal(lv["face_properties"]["region"][kept], fp["region"][src])
    assert (lv["face_properties"]["region"][~kept] == 0).all()


def test_bad_properties_raise_value_error():
    v, f = grid(3)
    with pytest.raises(ValueError, match=r"vertex_properties\['c'\]: expected shape \(16,\)"):
        gravifix.clean(v, f, vertex_properties={"c": np.zeros(5, np.float32)})
    with pytest.raises(ValueError, match="PLY scalar dtype"):
        gravifix.clean(v, f, vertex_properties={"c": np.zeros(16, np.int64)})
    with pytest.raises(ValueError, match="dict"):
        gravifix.clean(v, f, face_properties=[1, 2])
    with pytest.raises(ValueError, match="quality is written from the mesh's own field"):
        gravifix.clean(v, f, vertex_properties={"quality": np.zeros(16, np.float32)})
    with pytest.raises(ValueError, match="quality: expected shape"):
        gravifix.clean(v, f, quality=np.zeros(3))
