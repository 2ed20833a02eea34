// STL and OBJ inputs against PLY (docs/formats.md): writes a PLY's mesh as OBJ and STL, and times
// one reader on one file per process, so each peak resident set is its own (getrusage).
//   format_read export IN.ply OUT_BASE [--ascii-stl]  -> OUT_BASE.obj, OUT_BASE.stl [, OUT_BASE.ascii.stl]
//   format_read gravifix FILE     read_ply (an STL or OBJ converted into a spill first), as clean reads
//   format_read convert FILE      only the conversion into a binary PLY spill, as run reads
//   format_read tinyobj FILE      tinyobjloader 2.0.0rc10 ObjReader, then positions + triangles arrays
//   format_read assimp FILE       assimp 5.2.5 ReadFile(aiProcess_Triangulate), then the same arrays
// Prints: reader, wall seconds, MB/s of the file, CPU seconds, vertices, triangles, peak RSS MiB.
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <sys/resource.h>
#include <tiny_obj_loader.h>
#include <unistd.h>

#include <assimp/Importer.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "sample/mesh_exports.hpp"
#include "stream/mesh_formats.hpp"
#include "stream/ply_reader.hpp"

namespace {

struct Arrays {
  std::vector<float> xyz;
  std::vector<uint32_t> tris;
};

double peak_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

// User + system CPU seconds of the process so far: on a shared machine, steadier than wall time.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

Arrays with_tinyobj(const std::string& path) {
  tinyobj::ObjReaderConfig cfg;
  cfg.triangulate = true;
  cfg.vertex_color = false;
  tinyobj::ObjReader r;
  if (!r.ParseFromFile(path, cfg)) throw std::runtime_error(path + ": tinyobjloader: " + r.Error());
  Arrays a;
  a.xyz = r.GetAttrib().vertices;
  for (const auto& s : r.GetShapes())
    for (const auto& i : s.mesh.indices) a.tris.push_back(static_cast<uint32_t>(i.vertex_index));
  return a;
}

Arrays with_assimp(const std::string& path) {
  Assimp::Importer imp;
  const aiScene* s = imp.ReadFile(path, aiProcess_Triangulate);
  if (!s) throw std::runtime_error(path + ": assimp: " + imp.GetErrorString());
  Arrays a;
  for (unsigned m = 0; m < s->mNumMeshes; ++m) {
    const aiMesh* mesh = s->mMeshes[m];
    const uint32_t base = static_cast<uint32_t>(a.xyz.size() / 3);
    for (unsigned v = 0; v < mesh->mNumVertices; ++v)
      a.xyz.insert(a.xyz.end(), {mesh->mVertices[v].x, mesh->mVertices[v].y, mesh->mVertices[v].z});
    for (unsigned f = 0; f < mesh->mNumFaces; ++f)
      if (mesh->mFaces[f].mNumIndices == 3)
        for (int k = 0; k < 3; ++k) a.tris.push_back(base + mesh->mFaces[f].mIndices[k]);
  }
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: format_read export IN.ply OUT_BASE [--ascii-stl] | gravifix|convert|tinyobj|assimp FILE\n");
    return 2;
  }
  const std::string mode = argv[1], path = argv[2];
  try {
    if (mode == "export") {
      if (argc < 4) throw std::runtime_error("export needs IN.ply OUT_BASE");
      const gravifix::IndexedMesh m = gravifix::read_ply(path).mesh;
      const std::string base = argv[3];
      gravifix::write_obj(base + ".obj", m);
      gravifix::write_stl_binary(base + ".stl", m);
      if (argc > 4 && std::string(argv[4]) == "--ascii-stl") gravifix::write_stl_ascii(base + ".ascii.stl", m);
      std::printf("wrote %s.obj and %s.stl: %zu vertices, %zu faces\n", base.c_str(), base.c_str(), m.vertex_count(),
                  m.face_count());
      return 0;
    }
    const double mb = std::filesystem::file_size(path) / 1e6;
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    std::size_t nv = 0, nf = 0;
    if (mode == "gravifix") {
      const gravifix::PlyData d = gravifix::read_ply(path);
      nv = d.mesh.vertex_count(), nf = d.mesh.face_count();
    } else if (mode == "convert") {
      const std::string spill = "/tmp/format_read." + std::to_string(::getpid()) + ".ply";
      const gravifix::ConvertStats s = gravifix::convert_to_ply(path, gravifix::mesh_format_of(path), spill);
      std::filesystem::remove(spill);
      nv = s.vertices, nf = s.faces;
    } else if (mode == "tinyobj" || mode == "assimp") {
      const Arrays a = mode == "tinyobj" ? with_tinyobj(path) : with_assimp(path);
      nv = a.xyz.size() / 3, nf = a.tris.size() / 3;
    } else {
      throw std::runtime_error("unknown mode " + mode);
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s %s: %.2f s, %.0f MB/s, cpu %.2f s, %zu vertices, %zu triangles, peak %.0f MiB\n", mode.c_str(),
                std::filesystem::path(path).filename().c_str(), s, mb / s, cpu_seconds() - c0, nv, nf, peak_mib());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "format_read: %s\n", e.what());
    return 1;
  }
  return 0;
}
