#include "partition_stage.hpp"

#include <chrono>

#include "run_plan.hpp"
#include "run_report.hpp"
#include "core/memory.hpp"
#include "core/errors.hpp"

namespace gravifix {

Partition partition_input(const RunInput& run, RunReporter& report) {
  report.progress("partition", 0, 1);
  const auto t0 = std::chrono::steady_clock::now();
  const MappedPly& in = run.in();
  PartitionOptions po;
  po.clusters = run.plan.clusters;
  po.keep_largest_component = run.plan.clusters > 1;
  po.keep_vertex_owner = false;  // the clusters need only the shared bits
  po.buffer_bytes = run.plan.buffer_bytes;
  Partition part = partition_mesh(in, po, run.temp_path());
  in.release_pages();
  in.check_unchanged();
  // Faces in the header but no usable triangle: refused as `clean` refuses it, before anything
  // is written (the chunk folder goes with the run's temporary folder).
  const PartitionStats& ps = part.stats;
  if (ps.faces.triangles == ps.faces_at_nonfinite)
    throw no_usable_triangle_error(run.files.input, ps.faces.records, ps.faces.faces_too_short, ps.faces.invalid_faces,
                                   ps.faces_at_nonfinite);
  const uint32_t nc = part.cells->cell_count();
  report.step("partition", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), to_json(ps, nc),
              take_stage_peak());
  report.log() << "gravifix run " << run.files.input << ": " << run.plan.vertices << " vertices, " << ps.triangles
               << " triangles; " << nc << " cluster(s) of about " << (ps.triangles + nc - 1) / nc << " faces ("
               << ps.ghost_records << " ghost faces), " << run.plan.in_flight << " in flight, memory budget "
               << byte_text(run.plan.memory_budget) << "\n";
  return part;
}

}  // namespace gravifix
