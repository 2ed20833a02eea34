#include <sstream>
#include <stdexcept>

#include "convert.hpp"
#include "gravifix/simplify.hpp"
#include "pipeline/levels.hpp"
#include "simplify/guarded_simplify.hpp"
#include "simplify/qem_simplify.hpp"

namespace gravifix::api {

std::vector<Level> simplify(Mesh mesh, const SimplifyOptions& options, const ProgressCallback& progress) {
  detail::check_mesh(mesh, "simplify: mesh", {.faces_required = true, .finite_required = true});
  for (uint64_t t : options.targets)
    if (t == 0) throw std::invalid_argument("simplify: a target of 0 vertices");
  const detail::Reporter report(progress);
  report("simplify");
  return detail::translate_errors([&] {
    const IndexedMesh in = detail::to_internal(std::move(mesh));
    // The steps of `gravifix simplify` (src/cli/simplify_command.cpp) without the files: the
    // guarded collapse sequence, then each level checked, repaired and measured, the coarser
    // ones made again from a repaired level.
    gravifix::SimplifyOptions so;
    so.targets = options.targets;
    std::ostringstream guard_log;
    SimplifyResult r = simplify_guarded(in, so, &guard_log);
    if (!guard_log.str().empty()) report("simplify", 0, r.levels.size(), guard_log.str());
    std::unique_ptr<SurfaceComparer> reference;
    if (options.measure_error) reference = std::make_unique<SurfaceComparer>(in);
    std::vector<Level> out;
    LevelHooks hooks;
    hooks.after = [&](std::size_t i, const LevelOutcome& o) {
      const SimplifyLevel& level = r.levels[i];
      Level l;
      l.target = level.target;
      l.name = o.name;
      l.reached = level.reached;
      l.repaired = o.repaired;
      l.clean = o.clean;
      if (reference) {
        l.max_error_percent = o.max_error_percent;
        l.mean_error_percent = o.mean_error_percent;
      }
      l.log_line = o.log_line();
      report("level", i + 1, r.levels.size(), l.log_line);
      out.push_back(std::move(l));
    };
    make_levels(r, so, LevelOutput{.folder = {}, .stem = {}, .source_name = "mesh"}, reference.get(), hooks);  // no files
    // Moved out only now: remake_levels_below reads the finer level it starts from.
    for (std::size_t i = 0; i < r.levels.size(); ++i) {
      out[i].mesh = detail::to_public(std::move(r.levels[i].mesh));
      out[i].orig_index = std::move(r.levels[i].original_index);
    }
    return out;
  });
}

}  // namespace gravifix::api
