#include "simplify_stage.hpp"

#include <chrono>
#include <sstream>

#include "simplify/guarded_simplify.hpp"
#include "piecewise_simplify.hpp"
#include "run_plan.hpp"
#include "run_report.hpp"
#include "core/memory.hpp"

namespace gravifix {

namespace {

// The stitched mesh reduced to about `keep` vertices, piece by piece (walls one vertex line wide).
void simplify_pieces(const KdCells& cells, uint64_t keep, StitchResult& st, RunReporter& report) {
  report.progress("simplify in pieces", 0, 1);
  IndexedMesh& S = st.stitched;
  const uint64_t before = S.vertex_count();
  PiecewiseResult pw = simplify_in_pieces(S, cells, keep);
  const JsonFields j = to_json(pw, before);
  for (uint32_t& i : pw.original_index) i = st.stitched_clean_index[i];
  st.stitched_clean_index = std::move(pw.original_index);
  S = std::move(pw.mesh);
  trim_heap();
  report.step("simplify in pieces", pw.seconds, j, take_stage_peak());
  report.log() << "simplify in pieces: the stitched mesh " << before << " -> " << S.vertex_count() << " vertices in "
               << pw.pieces_simplified << " of " << pw.pieces << " pieces, " << pw.seconds << " s\n";
}

}  // namespace

SimplifyResult simplify_stitched(const RunInput& run, const KdCells& cells, StitchResult& st, RunReporter& report) {
  IndexedMesh& S = st.stitched;
  // The band is in the stitched mesh at full resolution, and it grows with the cluster count:
  // past 1.2x the plan, the stitched mesh is first reduced piece by piece, so the global pass
  // holds the planned size whatever the scan's.
  const uint64_t keep = run.plan.global_keep(cells.cell_count());
  if (keep > 0 && double(S.vertex_count()) > 1.2 * double(keep)) simplify_pieces(cells, keep, st, report);
  report.progress("simplify", 0, 1);
  const auto t0 = std::chrono::steady_clock::now();
  SimplifyOptions so;
  so.targets = run.plan.targets;
  so.recompute_normals = run.plan.recompute_normals;
  std::ostringstream guard_log;
  SimplifyResult sr = simplify_guarded(S, so, &guard_log);
  JsonFields j;
  j.add("input_vertices", S.vertex_count()).add("collapses", sr.collapses).add("levels", sr.levels.size());
  j.add("guarded_faces", sr.guarded_faces).add("intersection_rejections", sr.rejections.intersection);
  report.log() << "simplify: the stitched mesh (" << S.vertex_count() << " vertices, " << S.face_count() << " faces), "
               << sr.collapses << " collapses in " << sr.seconds << " s\n"
               << guard_log.str();
  const uint64_t peak = take_stage_peak();
  S = IndexedMesh();
  trim_heap();
  report.step("simplify", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), j, peak);
  return sr;
}

}  // namespace gravifix
