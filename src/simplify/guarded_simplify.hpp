#pragma once
// The simplifier guarded against crossings: the collapse sequence runs unguarded first, its levels
// are searched for self-intersections, and where collapses made some it runs again with the
// intersection guard (intersection_guard.hpp) watching the input faces around them. Every caller
// that makes levels goes through it: `simplify`, the clusters' pre-simplification, the pieces
// pass and the global pass of `run`, and the library.
#include <ostream>

#include "qem_simplify.hpp"

namespace gravifix {

/// The levels of `mesh` (simplify_mesh with `options`), each searched for self-intersections.
/// Where a level has some, the whole collapse sequence runs again with SimplifyOptions::watch
/// flagging the input faces around them, so the collapses there are tested exactly and the ones
/// that would cut through a nearby part are rejected; the regions of any crossings left are
/// added and it runs again, at most kGuardRounds times. A mesh whose first run makes no crossing
/// costs the search only, which a level's check then skips (SimplifyLevel::intersecting_pairs).
/// No rerun when the crossings outnumber the levels' faces (a soup: watching it is slow and
/// cannot make it clean).
/// `log`, when given, gets one line per run that found crossings.
constexpr int kGuardRounds = 3;
SimplifyResult simplify_guarded(const IndexedMesh& mesh, const SimplifyOptions& options, std::ostream* log = nullptr);

}  // namespace gravifix
