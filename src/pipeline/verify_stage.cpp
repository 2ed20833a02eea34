#include "verify_stage.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "mesh/clean_report.hpp"
#include "parked_mesh.hpp"
#include "run_plan.hpp"
#include "run_report.hpp"
#include "core/memory.hpp"
#include "verify_output.hpp"

namespace gravifix {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

void verify_written(const RunInput& run, uint32_t nc, StitchResult& st, CleanLog& total, RunReporter& report) {
  report.progress("verify", 0, 1);
  const auto t0 = std::chrono::steady_clock::now();
  const uint32_t cells = run.plan.verify_cells(st.clean_faces, nc);
  // The stitched mesh waits on disk meanwhile: verification has the most in flight.
  const std::string parked = (std::filesystem::path(run.temp_path()) / "stitched.bin").string();
  park_mesh(st.stitched, parked);
  trim_heap();
  const OutputCheck check = verify_mesh_file(run.files.clean_path, cells, run.temp_path(), st.native_edges, &st.proven);
  trim_heap();
  st.stitched = unpark_mesh(parked);
  total.output = check.diagnosis;
  total.output_intersecting_pairs = check.intersecting_pairs;
  total.native_boundary_edges = check.native_edges;
  total.native_boundary_loops = count_edge_loops(st.native_edges);
  total.native_edges_missing = check.native_edges_missing;
  total.unreferenced_vertices_dropped = 0;
  total.open_created_edges =
      open_created_edges(total.output.boundary_edges, total.native_boundary_edges, total.native_edges_missing);
  total.remaining = remaining_checks(total.output, total.output_intersecting_pairs, total.native_edges_missing,
                                     total.open_created_edges);
  total.success = total.remaining.empty();
  report.step("verify", since(t0),
              JsonFields()
                  .add("clusters", check.clusters)
                  .add("remaining", total.remaining.size())
                  .add("proven_faces", check.proven_faces)
                  .add("proof_matched", check.proof_matched),
              take_stage_peak());
  total.timings = report.timings();
}

}  // namespace gravifix
