#pragma once
// Stage 1 of `run` (docs/run.md): map the input and plan the run. The input is memory-mapped (an
// ascii body spilled to binary), refused early when the disks cannot hold what the run will
// write or when its coordinates are misread, and the temporaries are claimed (run_lock.hpp).
// The plan — cluster size, clusters in flight, the pre-simplification ratio, the verification's
// cells — is made here, once, from the budget and the input alone (not the machine: the cut
// decides the bytes written).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "chunk_store.hpp"
#include "cluster_stage.hpp"
#include "face_attribute_table.hpp"
#include "run_lock.hpp"
#include "run_pipeline.hpp"
#include "stream/mapped_ply.hpp"

namespace gravifix {

class RunReporter;

/// Where a run reads and writes.
struct RunFiles {
  std::string input;
  std::filesystem::path out_dir;   // the output folder (the input's folder without --out)
  std::filesystem::path temp_parent;  // where the chunk folder goes (--temp-dir, else out_dir)
  std::string stem, name;          // of the input: "scan", "scan.ply"
  std::string clean_path;          // out_dir/stem_clean.ply
};
RunFiles run_files(const std::string& input, const RunOptions& options);

/// The budget's arithmetic, made once from the budget and the input.
struct RunPlan {
  uint64_t vertices = 0, face_records = 0;  // the input's, from its header
  uint64_t memory_budget = 0;
  unsigned threads = 1;
  uint64_t for_clusters = 0;    // the budget's share for the clusters in flight (bytes)
  uint64_t cluster_faces = 0;   // faces per cluster
  uint32_t clusters = 1;        // planned; the partition makes exactly these
  unsigned in_flight = 1;       // clusters cleaned at once
  uint64_t buffer_bytes = 0;    // the partition's chunk buffers, all together
  uint64_t largest_target = 0;  // the largest level target under the input's vertex count (0: none)
  std::vector<uint64_t> targets;  // the levels, as asked
  uint64_t min_vertices = 0;
  uint32_t max_iterations = 10;
  bool measure_error = true;
  bool fixed_cluster_faces = false;  // --cluster-faces: the verification uses as many cells
  bool recompute_normals = false;    // --recompute-normals (docs/attributes.md)
  /// The vertex attributes' bytes per vertex (run_attributes: with input_index and created).
  /// They are read from the map, never held per input vertex; a cluster holds them twice per
  /// vertex (its mesh and its clean result: about once per face), the global pass twice per
  /// vertex (the stitched mesh and a level): added to the per-face and per-vertex costs.
  uint64_t attribute_bytes = 0;

  /// What each cluster does, once the partition made `clusters` cells.
  ClusterPlan cluster_plan(uint32_t clusters) const;
  /// The vertices the global QEM pass is planned to start from (0: no plan, a single cluster).
  uint64_t global_keep(uint32_t clusters) const;
  /// Cells for verifying the written clean mesh of `clean_faces` faces.
  uint32_t verify_cells(uint64_t clean_faces, uint32_t clusters) const;

 private:
  double planned_keep(uint32_t clusters) const;  // global_keep before rounding (0: none)
};
RunPlan plan_run(uint64_t vertices, uint64_t face_records, const RunOptions& options, uint64_t attribute_bytes = 0);

/// What stage 1 opens, held for the whole run (destroyed in reverse: the mapping, then the chunk
/// folder, then the locks).
struct RunInput {
  RunFiles files;
  RunPlan plan;
  std::unique_ptr<RunLock> lock_out, lock_temp;
  std::unique_ptr<TempFolder> temp;
  std::unique_ptr<MappedPly> mesh;
  std::unique_ptr<FaceAttributeTable> faces;  // the input's face attributes (empty when it has none)
  const MappedPly& in() const { return *mesh; }
  const FaceAttributeTable& face_attributes() const { return *faces; }
  const std::string& temp_path() const { return temp->path(); }
};

/// Stage 1. Throws IoError (no room, no folder), InputError / PlyError (bad input).
RunInput map_and_plan(const RunFiles& files, const RunOptions& options, RunReporter& report);

}  // namespace gravifix
