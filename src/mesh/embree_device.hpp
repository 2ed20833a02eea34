#pragma once
// One Embree device for the process. A device owns thread pools and memory caches; `run` builds
// thousands of small BVHs (every cluster's intersection search, every error block), and a device
// per BVH left its caches behind in the resident set.
#include <embree3/rtcore.h>

namespace gravifix {

/// Created on first use (thread-safe), never released. Throws std::runtime_error if Embree fails.
RTCDevice shared_embree_device();

}  // namespace gravifix
