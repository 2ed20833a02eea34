#include "face_attribute_table.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "core/errors.hpp"
#include "stream/mapped_file.hpp"
#include "stream/mapped_ply.hpp"

namespace gravifix {

FaceAttributeTable::FaceAttributeTable(const MappedPly& in, const std::string& folder)
    : layout_(in.face_attribute_layout()) {
  if (layout_.empty()) return;
  zeros_.assign(layout_.stride, 0);
  const std::string path = (std::filesystem::path(folder) / "face_attributes").string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw IoError(path + ": cannot create the face attribute table");
  bool ok = true;
  try {
    in.for_each_face_attribute_block([&](const uint8_t* bytes, std::size_t n) {
      ok = ok && std::fwrite(bytes, layout_.stride, n, f) == n;
      triangles_ += n;
    });
  } catch (...) {
    std::fclose(f);
    throw;
  }
  ok = std::fclose(f) == 0 && ok;
  if (!ok) throw IoError(path + ": write failed (disk full?)");
  in.release_pages();
  if (triangles_) file_ = std::make_unique<MappedFile>(path);
}

FaceAttributeTable::~FaceAttributeTable() = default;

const uint8_t* FaceAttributeTable::of(uint32_t t) const {
  if (t == kNoSourceFace) return zeros_.data();
  if (t >= triangles_) throw std::logic_error("run: face source past the input's triangles");
  return reinterpret_cast<const uint8_t*>(file_->data()) + uint64_t(t) * layout_.stride;
}

void FaceAttributeTable::append(uint32_t source, PropertyBlock& out) const {
  const uint8_t* b = of(source);
  out.bytes.insert(out.bytes.end(), b, b + layout_.stride);
}

void FaceAttributeTable::release_pages() const {
  if (!file_) return;
  const uintptr_t page = static_cast<uintptr_t>(::sysconf(_SC_PAGESIZE));
  const uintptr_t a = reinterpret_cast<uintptr_t>(file_->data());
  const uintptr_t hi = (a + file_->size()) & ~(page - 1);
  if (hi > a) ::madvise(reinterpret_cast<void*>(a), hi - a, MADV_DONTNEED);
}

}  // namespace gravifix
