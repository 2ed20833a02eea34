// The process's one Embree device, made on first use.
#include "embree_device.hpp"

#include <stdexcept>

namespace gravifix {

RTCDevice shared_embree_device() {
  static RTCDevice device = rtcNewDevice(nullptr);
  if (!device) throw std::runtime_error("embree: rtcNewDevice failed");
  return device;
}

}  // namespace gravifix
