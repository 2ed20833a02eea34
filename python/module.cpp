// The Python module gravifix._gravifix over the public C++ API (include/gravifix). Arrays come in
// as numpy arrays and are copied once into the library's arrays (with the dtype conversion);
// results leave as numpy arrays that own the library's arrays (no copy). The GIL is released
// while the library works. The Python-facing functions are in gravifix/__init__.py.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <cstring>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "gravifix/gravifix.hpp"

namespace py = pybind11;
namespace gfx = gravifix::api;

namespace {

[[noreturn]] void bad(const std::string& what) { throw py::value_error(what); }

std::string shape_text(const py::array& a) { return py::str(a.attr("shape")); }

py::array as_array(const py::handle& h, const std::string& name) {
  if (!py::isinstance<py::array>(h)) bad(name + ": expected a numpy array, got " + std::string(py::str(h.get_type())));
  return py::reinterpret_borrow<py::array>(h);
}

// (n, 3) floating point -> xyz doubles.
std::vector<double> read_vertices(const py::handle& h, const std::string& name) {
  const py::array a = as_array(h, name);
  if (a.ndim() != 2 || a.shape(1) != 3)
    bad(name + ": expected shape (n, 3), got " + shape_text(a));
  const char kind = a.dtype().kind();
  if (kind != 'f') bad(name + ": expected a float32 or float64 array, got dtype " + std::string(py::str(a.dtype())));
  auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  std::vector<double> out(static_cast<std::size_t>(d.size()));
  if (!out.empty()) std::memcpy(out.data(), d.data(), out.size() * sizeof(double));
  return out;
}

// (m, 3) integers in [0, vertices) -> uint32 indices.
std::vector<uint32_t> read_faces(const py::handle& h, std::size_t vertices, const std::string& name) {
  const py::array a = as_array(h, name);
  if (a.ndim() != 2 || a.shape(1) != 3)
    bad(name + ": expected shape (m, 3) (triangles), got " + shape_text(a));
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u') bad(name + ": expected an integer array, got dtype " + std::string(py::str(a.dtype())));
  auto d = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  const int64_t* p = d.data();
  std::vector<uint32_t> out(static_cast<std::size_t>(d.size()));
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (p[i] < 0 || static_cast<uint64_t>(p[i]) >= vertices)
      bad(name + ": face " + std::to_string(i / 3) + " uses vertex " + std::to_string(p[i]) + ", but there are " +
          std::to_string(vertices) + " vertices");
    out[i] = static_cast<uint32_t>(p[i]);
  }
  return out;
}

// None, or (n, 3) / (n, 4) uint8 -> rgba.
std::vector<uint8_t> read_colors(const py::handle& h, std::size_t vertices, const std::string& name) {
  if (h.is_none()) return {};
  const py::array a = as_array(h, name);
  if (a.ndim() != 2 || (a.shape(1) != 3 && a.shape(1) != 4) || static_cast<std::size_t>(a.shape(0)) != vertices)
    bad(name + ": expected shape (" + std::to_string(vertices) + ", 3) or (" + std::to_string(vertices) +
        ", 4), one rgb(a) row per vertex, got " + shape_text(a));
  if (a.dtype().kind() != 'u' || a.dtype().itemsize() != 1)
    bad(name + ": expected a uint8 array, got dtype " + std::string(py::str(a.dtype())));
  auto d = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
  const std::size_t channels = static_cast<std::size_t>(a.shape(1));
  std::vector<uint8_t> out(4 * vertices, 255);
  for (std::size_t v = 0; v < vertices; ++v)
    for (std::size_t c = 0; c < channels; ++c) out[4 * v + c] = d.data()[channels * v + c];
  return out;
}

// The numpy dtype of each scalar type, in ScalarType's order.
const char* const kDtypes[] = {"int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};

gfx::ScalarType scalar_type_of(const py::array& a, const std::string& name) {
  const char kind = a.dtype().kind();
  const auto size = a.dtype().itemsize();
  using T = gfx::ScalarType;
  if (kind == 'i' && size == 1) return T::int8;
  if (kind == 'u' && size == 1) return T::uint8;
  if (kind == 'i' && size == 2) return T::int16;
  if (kind == 'u' && size == 2) return T::uint16;
  if (kind == 'i' && size == 4) return T::int32;
  if (kind == 'u' && size == 4) return T::uint32;
  if (kind == 'f' && size == 4) return T::float32;
  if (kind == 'f' && size == 8) return T::float64;
  bad(name + ": expected a PLY scalar dtype (int8, uint8, int16, uint16, int32, uint32, float32, float64), got " +
      std::string(py::str(a.dtype())));
}

// None, or a dict {name: (items,) array} -> one record per item, the properties in the dict's
// order, each value in its array's type (native byte order).
gfx::PropertyBlock read_properties(const py::handle& h, std::size_t items, const std::string& name) {
  gfx::PropertyBlock b;
  if (h.is_none()) return b;
  if (!py::isinstance<py::dict>(h)) bad(name + ": expected a dict of numpy arrays (name -> one value per item)");
  std::vector<py::array> columns;
  for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(h)) {
    if (!py::isinstance<py::str>(key)) bad(name + ": property names must be strings");
    const std::string prop = key.cast<std::string>();
    const std::string what = name + "['" + prop + "']";
    const py::array a = as_array(value, what);
    if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != items)
      bad(what + ": expected shape (" + std::to_string(items) + ",), one value per item, got " + shape_text(a));
    const gfx::ScalarType t = scalar_type_of(a, what);
    b.add(prop, t);
    columns.push_back(py::module_::import("numpy").attr("ascontiguousarray")(a, kDtypes[static_cast<int>(t)]));
  }
  b.bytes.resize(items * b.stride);
  for (std::size_t p = 0; p < columns.size(); ++p) {
    const std::size_t size = gfx::scalar_size(b.properties[p].type), offset = b.properties[p].offset;
    const auto* from = static_cast<const uint8_t*>(columns[p].data());
    for (std::size_t i = 0; i < items; ++i) std::memcpy(&b.bytes[i * b.stride + offset], from + i * size, size);
  }
  return b;
}

// One record per item -> {name: (items,) array}, in the block's order (copied out of the records).
py::dict properties_dict(const gfx::PropertyBlock& b) {
  py::dict d;
  const std::size_t items = b.items();
  for (const gfx::Property& p : b.properties) {
    const std::size_t size = gfx::scalar_size(p.type);
    const py::dtype type{std::string(kDtypes[static_cast<int>(p.type)])};
    py::array a(type, std::vector<py::ssize_t>{static_cast<py::ssize_t>(items)});
    auto* to = static_cast<uint8_t*>(a.mutable_data());
    for (std::size_t i = 0; i < items; ++i) std::memcpy(to + i * size, &b.bytes[i * b.stride + p.offset], size);
    d[py::str(p.name)] = a;
  }
  return d;
}

// None, or (n,) floating point -> float per vertex.
std::vector<float> read_quality(const py::handle& h, std::size_t vertices) {
  if (h.is_none()) return {};
  const py::array a = as_array(h, "quality");
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != vertices)
    bad("quality: expected shape (" + std::to_string(vertices) + ",), one per vertex, got " + shape_text(a));
  if (a.dtype().kind() != 'f') bad("quality: expected a float array, got dtype " + std::string(py::str(a.dtype())));
  auto d = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
  return std::vector<float>(d.data(), d.data() + d.size());
}

// The optional per-vertex and per-face values beyond positions, faces and colour.
struct Extras {
  py::handle quality = py::none(), vertex_properties = py::none(), face_properties = py::none();
};

gfx::Mesh read_mesh(const py::handle& vertices, const py::handle& faces, const py::handle& colors,
                    const Extras& extras = {}) {
  gfx::Mesh m;
  m.positions = read_vertices(vertices, "vertices");
  m.triangles = read_faces(faces, m.vertex_count(), "faces");
  m.colors = read_colors(colors, m.vertex_count(), "colors");
  m.quality = read_quality(extras.quality, m.vertex_count());
  m.vertex_properties = read_properties(extras.vertex_properties, m.vertex_count(), "vertex_properties");
  m.face_properties = read_properties(extras.face_properties, m.face_count(), "face_properties");
  return m;
}

// A numpy array that owns `v` (moved to the heap, freed with the array): no copy.
template <class T>
py::array give(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(v));
  py::capsule free_it(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owned->data(), free_it);
}

py::dict mesh_dict(gfx::Mesh&& m) {
  py::dict d;
  const auto nv = static_cast<py::ssize_t>(m.vertex_count()), nf = static_cast<py::ssize_t>(m.face_count());
  d["vertices"] = give(std::move(m.positions), {nv, 3});
  d["faces"] = give(std::move(m.triangles), {nf, 3});
  d["colors"] = m.colors.empty() ? py::object(py::none()) : py::object(give(std::move(m.colors), {nv, 4}));
  d["quality"] = m.quality.empty() ? py::object(py::none()) : py::object(give(std::move(m.quality), {nv}));
  d["vertex_properties"] = properties_dict(m.vertex_properties);
  d["face_properties"] = properties_dict(m.face_properties);
  return d;
}

py::dict diagnosis_dict(const gfx::Diagnosis& g) {
  py::dict d;
  d["vertices"] = g.vertices;
  d["faces"] = g.faces;
  d["shells"] = g.shells;
  d["welded_shells"] = g.welded_shells;
  d["boundary_edges"] = g.boundary_edges;
  d["boundary_loops"] = g.boundary_loops;
  d["nonmanifold_edges"] = g.nonmanifold_edges;
  d["nonmanifold_vertices"] = g.nonmanifold_vertices;
  d["inconsistent_edges"] = g.inconsistent_edges;
  d["degenerate_faces"] = g.degenerate_faces;
  d["duplicate_vertices"] = g.duplicate_vertices;
  d["duplicate_faces"] = g.duplicate_faces;
  d["unreferenced_vertices"] = g.unreferenced_vertices;
  d["invalid_vertices"] = g.invalid_vertices;
  d["euler_characteristic"] = g.euler_characteristic;
  d["area"] = g.area;
  d["bbox_diagonal"] = g.bbox_diagonal;
  d["intersecting_pairs"] = g.intersecting_pairs < 0 ? py::object(py::none()) : py::object(py::int_(g.intersecting_pairs));
  d["header_vertices"] = g.header_vertices;
  d["header_faces"] = g.header_faces;
  d["point_cloud"] = g.point_cloud;
  d["has_colors"] = g.has_colors;
  d["polygons_triangulated"] = g.read.polygons_triangulated;
  d["faces_too_short"] = g.read.faces_too_short;
  d["invalid_faces"] = g.read.invalid_faces;
  d["nonfinite_vertices"] = g.read.nonfinite_vertices;
  d["needs_cleaning"] = g.needs_cleaning;
  d["seconds"] = g.seconds;
  return d;
}

py::dict distances_dict(const gfx::Distances& s) {
  py::dict d;
  d["max"] = s.max;
  d["mean"] = s.mean;
  d["rms"] = s.rms;
  d["samples"] = s.samples;
  return d;
}

// A Python progress callable for the library: called with the GIL held; an exception it raises
// cancels the call and is raised again from it.
struct PyProgress {
  py::object callable;
  std::exception_ptr raised;
  gfx::ProgressCallback callback() {
    if (callable.is_none()) return {};
    return [this](const gfx::Progress& p) {
      py::gil_scoped_acquire gil;
      try {
        py::dict d;
        d["stage"] = p.stage;
        d["done"] = p.done;
        d["total"] = p.total;
        d["elapsed_seconds"] = p.elapsed_seconds;
        d["eta_seconds"] = p.eta_seconds;
        d["message"] = p.message;
        const py::object r = callable(d);
        return r.is_none() || r.cast<bool>();
      } catch (...) {
        raised = std::current_exception();
        return false;
      }
    };
  }
  // After a Cancelled: the callback's own exception, if it raised one.
  void rethrow() {
    if (raised) std::rethrow_exception(raised);
  }
};

}  // namespace

// The module's whole surface, one binding after another: longer than a function should be, but a
// list to read top to bottom (the errors, then one `m.def` per public call), with the work in the
// helpers above.
PYBIND11_MODULE(_gravifix, m) {
  m.doc() = "gravifix: clean and simplify 3D scans (the C++ library's Python binding)";
  static py::exception<gfx::InputError> input_error(m, "InputError", PyExc_RuntimeError);
  static py::exception<gfx::PlyError> ply_error(m, "PlyError", input_error.ptr());
  static py::exception<gfx::IoError> io_error(m, "IoError", input_error.ptr());
  static py::exception<gfx::Cancelled> cancelled(m, "Cancelled", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const gfx::PlyError& e) {
      ply_error(e.what());
    } catch (const gfx::IoError& e) {
      io_error(e.what());
    } catch (const gfx::InputError& e) {
      input_error(e.what());
    } catch (const gfx::Cancelled& e) {
      cancelled(e.what());
    }
  });
  m.attr("__version__") = gfx::version();
  m.attr("git_revision") = gfx::git_revision();

  m.def("read_ply", [](const std::filesystem::path& path) {
    gfx::Mesh mesh;
    {
      py::gil_scoped_release free;
      mesh = gfx::read_ply(path.string());
    }
    return mesh_dict(std::move(mesh));
  }, py::arg("path"));

  m.def("write_ply", [](const std::filesystem::path& path, const py::handle& vertices, const py::handle& faces,
                        const py::handle& colors, const py::handle& orig_index, const py::handle& quality,
                        const py::handle& vertex_properties, const py::handle& face_properties) {
    gfx::Mesh mesh = read_mesh(vertices, faces, colors, Extras{quality, vertex_properties, face_properties});
    std::vector<uint32_t> orig;
    if (!orig_index.is_none()) {
      const py::array a = as_array(orig_index, "orig_index");
      if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != mesh.vertex_count())
        bad("orig_index: expected shape (" + std::to_string(mesh.vertex_count()) + ",), one per vertex");
      if (a.dtype().kind() != 'i' && a.dtype().kind() != 'u') bad("orig_index: expected an integer array");
      auto d = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
      for (py::ssize_t i = 0; i < d.size(); ++i) {
        if (d.data()[i] < 0 || d.data()[i] > INT32_MAX) bad("orig_index: value " + std::to_string(d.data()[i]) + " out of range");
        orig.push_back(static_cast<uint32_t>(d.data()[i]));
      }
    }
    py::gil_scoped_release free;
    gfx::write_ply(path.string(), mesh, orig_index.is_none() ? nullptr : &orig);
  }, py::arg("path"), py::arg("vertices"), py::arg("faces"), py::arg("colors") = py::none(),
     py::arg("orig_index") = py::none(), py::arg("quality") = py::none(), py::arg("vertex_properties") = py::none(),
     py::arg("face_properties") = py::none());

  m.def("diagnose_file", [](const std::string& path, bool intersections) {
    gfx::Diagnosis d;
    {
      py::gil_scoped_release free;
      d = gfx::diagnose(path, gfx::DiagnoseOptions{intersections});
    }
    return diagnosis_dict(d);
  }, py::arg("path"), py::arg("intersections") = false);

  m.def("diagnose_mesh", [](const py::handle& vertices, const py::handle& faces, bool intersections) {
    gfx::Mesh mesh = read_mesh(vertices, faces, py::none());
    gfx::Diagnosis d;
    {
      py::gil_scoped_release free;
      d = gfx::diagnose(std::move(mesh), gfx::DiagnoseOptions{intersections});
    }
    return diagnosis_dict(d);
  }, py::arg("vertices"), py::arg("faces"), py::arg("intersections") = false);

  m.def("clean", [](const py::handle& vertices, const py::handle& faces, const py::handle& colors,
                    uint32_t max_iterations, double join_tolerance_edges, bool refine, const py::handle& quality,
                    const py::handle& vertex_properties, const py::handle& face_properties) {
    gfx::Mesh mesh = read_mesh(vertices, faces, colors, Extras{quality, vertex_properties, face_properties});
    gfx::CleanOptions o;
    o.max_iterations = max_iterations;
    o.join_tolerance_edges = join_tolerance_edges;
    o.refine = refine;
    gfx::CleanResult r;
    {
      py::gil_scoped_release free;
      r = gfx::clean(std::move(mesh), o);
    }
    py::dict log;
    log["success"] = r.success;
    log["remaining"] = r.remaining;
    log["status"] = r.status;
    log["text"] = r.log;
    log["json"] = r.log_json;
    const auto nv = static_cast<py::ssize_t>(r.mesh.vertex_count()), nf = static_cast<py::ssize_t>(r.mesh.face_count());
    log["filled"] = give(std::move(r.mesh.filled), {nf});
    log["original_vertex"] = give(std::move(r.original_vertex), {nv});
    py::dict out = mesh_dict(std::move(r.mesh));
    for (const char* k : {"quality", "vertex_properties", "face_properties"}) log[k] = out[k];
    return py::make_tuple(out["vertices"], out["faces"], out["colors"], log);
  }, py::arg("vertices"), py::arg("faces"), py::arg("colors") = py::none(), py::arg("max_iterations") = 10,
     py::arg("join_tolerance_edges") = 0.25, py::arg("refine") = true, py::arg("quality") = py::none(),
     py::arg("vertex_properties") = py::none(), py::arg("face_properties") = py::none());

  m.def("simplify", [](const py::handle& vertices, const py::handle& faces, const std::vector<uint64_t>& targets,
                       const py::handle& colors, bool measure_error, const py::handle& quality,
                       const py::handle& vertex_properties, const py::handle& face_properties) {
    gfx::Mesh mesh = read_mesh(vertices, faces, colors, Extras{quality, vertex_properties, face_properties});
    gfx::SimplifyOptions o;
    o.targets = targets;
    o.measure_error = measure_error;
    std::vector<gfx::Level> levels;
    {
      py::gil_scoped_release free;
      levels = gfx::simplify(std::move(mesh), o);
    }
    py::list out;
    for (gfx::Level& l : levels) {
      const auto nv = static_cast<py::ssize_t>(l.mesh.vertex_count());
      py::dict d = mesh_dict(std::move(l.mesh));
      d["orig_index"] = give(std::move(l.orig_index), {nv});
      d["target"] = l.target;
      d["name"] = l.name;
      d["reached"] = l.reached;
      d["repaired"] = l.repaired;
      d["clean"] = l.clean;
      d["max_error_percent"] = measure_error ? py::object(py::float_(l.max_error_percent)) : py::object(py::none());
      d["mean_error_percent"] = measure_error ? py::object(py::float_(l.mean_error_percent)) : py::object(py::none());
      d["log"] = l.log_line;
      out.append(d);
    }
    return out;
  }, py::arg("vertices"), py::arg("faces"), py::arg("targets"), py::arg("colors") = py::none(),
     py::arg("measure_error") = true, py::arg("quality") = py::none(), py::arg("vertex_properties") = py::none(),
     py::arg("face_properties") = py::none());

  m.def("run", [](const std::string& path, const std::string& out_dir, uint64_t memory_budget, unsigned threads,
                  const std::vector<uint64_t>& targets, uint64_t min_vertices, uint32_t max_iterations,
                  bool measure_error, const py::object& progress) {
    gfx::RunOptions o;
    o.memory_budget = memory_budget;
    o.threads = threads;
    o.targets = targets;
    o.min_vertices = min_vertices;
    o.max_iterations = max_iterations;
    o.measure_error = measure_error;
    PyProgress cb{progress, nullptr};
    gfx::RunResult r;
    try {
      py::gil_scoped_release free;
      r = gfx::run(path, out_dir, o, cb.callback());
    } catch (const gfx::Cancelled&) {
      cb.rethrow();
      throw;
    }
    py::dict d;
    d["status"] = r.status;
    d["clean_ok"] = r.clean_ok;
    d["levels_ok"] = r.levels_ok;
    d["clean_path"] = r.clean_path;
    d["level_paths"] = r.level_paths;
    d["log"] = r.log;
    d["log_json_lines"] = r.log_json_lines;
    d["clusters"] = r.clusters;
    d["seconds"] = r.seconds;
    return d;
  }, py::arg("path"), py::arg("out_dir"), py::arg("memory_budget"), py::arg("threads"), py::arg("targets"),
     py::arg("min_vertices"), py::arg("max_iterations"), py::arg("measure_error"), py::arg("progress"));

  m.def("compare", [](const py::handle& av, const py::handle& af, const py::handle& bv, const py::handle& bf) {
    gfx::Mesh a = read_mesh(av, af, py::none()), b = read_mesh(bv, bf, py::none());
    gfx::Comparison c;
    {
      py::gil_scoped_release free;
      c = gfx::compare(std::move(a), std::move(b));
    }
    py::dict d;
    d["a_to_b"] = distances_dict(c.a_to_b);
    d["b_to_a"] = distances_dict(c.b_to_a);
    d["hausdorff"] = c.hausdorff;
    d["diagonal_a"] = c.diagonal_a;
    d["hausdorff_percent"] = c.hausdorff_percent;
    return d;
  }, py::arg("a_vertices"), py::arg("a_faces"), py::arg("b_vertices"), py::arg("b_faces"));
}
