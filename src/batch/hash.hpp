#pragma once
// 64-bit FNV-1a (Fowler, Noll, Vo): the batch's fingerprint of an input file (to tell a changed
// scan from the one a record was made for) and of a shard plan's inputs (its fingerprint). Not
// cryptographic, and need not be: it guards against edits and copies, not against an adversary.
#include <cstdint>
#include <string>
#include <string_view>

namespace gravifix::batch {

uint64_t fnv1a64(std::string_view bytes, uint64_t hash = 0xcbf29ce484222325ULL);

/// The hash of the whole file, read in 1 MiB pieces. Throws IoError naming the file.
uint64_t fnv1a64_file(const std::string& path);

/// 16 lower-case hex digits.
std::string hex64(uint64_t value);

}  // namespace gravifix::batch
