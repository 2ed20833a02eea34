#pragma once
// The glue between the public types (include/gravifix) and the internal ones (src/*): moving
// mesh arrays across without copying, checking what a caller hands in, translating internal
// errors into the public ones, and the progress points of the in-core calls.
#include <chrono>
#include <string>

#include "gravifix/errors.hpp"
#include "gravifix/mesh.hpp"
#include "gravifix/progress.hpp"
#include "core/errors.hpp"
#include "core/indexed_mesh.hpp"

namespace gravifix::api::detail {

/// What a call requires of the mesh it is given, beyond consistent array sizes and in-range indices.
struct MeshRules {
  bool faces_required = false;   // at least one face
  bool finite_required = false;  // no NaN/Inf coordinate
};

/// Throws std::invalid_argument naming `what` ("simplify: mesh") and the first problem.
void check_mesh(const Mesh& mesh, const std::string& what, const MeshRules& rules = {});

IndexedMesh to_internal(Mesh&& mesh);
Mesh to_public(IndexedMesh&& mesh);

/// The progress points of one call: each report() passes the step to the callback and throws
/// Cancelled when it returns false.
class Reporter {
 public:
  explicit Reporter(const ProgressCallback& callback) : callback_(callback) {}
  void operator()(const std::string& stage, uint64_t done = 0, uint64_t total = 0, const std::string& message = {}) const;
  double elapsed() const;

 private:
  const ProgressCallback& callback_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// Runs `f`, rethrowing the internal input errors as the public ones (same message).
template <class F>
auto translate_errors(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const gravifix::PlyError& e) {
    throw api::PlyError(e.what(), e.file());
  } catch (const gravifix::IoError& e) {
    throw api::IoError(e.what());
  } catch (const gravifix::InputError& e) {
    throw api::InputError(e.what());
  }
}

}  // namespace gravifix::api::detail
