#pragma once
// The input's face attributes for `run` (docs/attributes.md), one fixed-size record per input
// triangle in a file of the run's temporary folder: the stages carry only each face's source
// triangle, and the writers look its bytes up here. Nothing is held in memory but mapped pages.
#include <cstdint>
#include <memory>
#include <string>

#include "core/property_block.hpp"

namespace gravifix {

class MappedFile;
class MappedPly;

/// The source of a face no input triangle stands for as it is (made by cleaning).
constexpr uint32_t kNoSourceFace = 0xFFFFFFFFu;

class FaceAttributeTable {
 public:
  /// Writes `in`'s face attributes to `folder` (nothing when its faces have none). Throws IoError.
  FaceAttributeTable(const MappedPly& in, const std::string& folder);
  ~FaceAttributeTable();
  FaceAttributeTable(const FaceAttributeTable&) = delete;
  FaceAttributeTable& operator=(const FaceAttributeTable&) = delete;

  bool empty() const { return layout_.empty(); }
  const PropertyBlock& layout() const { return layout_; }
  /// Triangle t's bytes (layout().stride), or zeros for kNoSourceFace.
  const uint8_t* of(uint32_t t) const;
  /// Copies `source`'s bytes, one record per source triangle, into `out` (layout's stride each).
  void append(uint32_t source, PropertyBlock& out) const;
  void release_pages() const;

 private:
  PropertyBlock layout_;
  std::unique_ptr<MappedFile> file_;
  std::vector<uint8_t> zeros_;
  uint64_t triangles_ = 0;
};

}  // namespace gravifix
