#pragma once
// The OpenMesh peer's simplification, as bench_simplify and ref_openmesh both run it: the
// Decimater with quadrics and the normal-flip guard, to `target` vertices, then garbage collection.
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <cstddef>

using OMesh = OpenMesh::TriMesh_ArrayKernelT<>;

inline void openmesh_decimate(OMesh& m, std::size_t target) {
  OpenMesh::Decimater::DecimaterT<OMesh> dec(m);
  OpenMesh::Decimater::ModQuadricT<OMesh>::Handle quadric;
  OpenMesh::Decimater::ModNormalFlippingT<OMesh>::Handle flipping;
  dec.add(quadric);
  dec.add(flipping);
  dec.initialize();
  dec.decimate_to(target);
  m.garbage_collection();
}
