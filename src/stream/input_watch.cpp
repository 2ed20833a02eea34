#include "input_watch.hpp"

#include <signal.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <mutex>

namespace gravifix {

namespace {

// Enough for every mapping a run holds at once (the input, its spill, the clean mesh it verifies,
// a few readers in tests running in parallel).
constexpr int kSlots = 64;

struct Slot {
  std::atomic<std::uintptr_t> begin{0}, end{0};  // [begin, end) watched; begin 0: free
  std::atomic<bool> faulted{false};
};

Slot g_slots[kSlots];
std::uintptr_t g_page = 4096;  // set before the handler is installed (sysconf is not signal-safe)
struct sigaction g_previous {};
std::once_flag g_installed;

void on_sigbus(int sig, siginfo_t* info, void* context) {
  const auto a = reinterpret_cast<std::uintptr_t>(info->si_addr);
  for (Slot& s : g_slots) {
    const std::uintptr_t b = s.begin.load(std::memory_order_acquire), e = s.end.load(std::memory_order_acquire);
    if (b == 0 || a < b || a >= e) continue;
    void* page = reinterpret_cast<void*>(a & ~(g_page - 1));
    if (::mmap(page, g_page, PROT_READ, MAP_FIXED | MAP_PRIVATE | MAP_ANONYMOUS, -1, 0) == MAP_FAILED) break;
    s.faulted.store(true, std::memory_order_release);
    return;  // the faulting read is made again, on the zero page
  }
  // Not one of ours: what would have happened without this handler.
  if (g_previous.sa_flags & SA_SIGINFO) {
    if (g_previous.sa_sigaction) return g_previous.sa_sigaction(sig, info, context);
  } else if (g_previous.sa_handler != SIG_DFL && g_previous.sa_handler != SIG_IGN) {
    return g_previous.sa_handler(sig);
  }
  ::signal(sig, SIG_DFL);  // the read faults again on return and the default action ends the process
}

void install() {
  g_page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  struct sigaction sa {};
  sa.sa_sigaction = on_sigbus;
  sa.sa_flags = SA_SIGINFO | SA_NODEFER;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGBUS, &sa, &g_previous);
}

}  // namespace

int watch_mapping(const void* data, std::size_t bytes) noexcept {
  if (!data || bytes == 0) return -1;
  std::call_once(g_installed, install);
  const auto b = reinterpret_cast<std::uintptr_t>(data);
  static std::mutex claim;  // between watchers only: the handler reads the atomics alone
  std::lock_guard<std::mutex> lock(claim);
  for (int i = 0; i < kSlots; ++i) {
    if (g_slots[i].begin.load() != 0) continue;
    // end before begin: the handler never sees a slot whose begin is set and end is stale.
    g_slots[i].faulted.store(false);
    g_slots[i].end.store(b + bytes, std::memory_order_release);
    g_slots[i].begin.store(b, std::memory_order_release);
    return i;
  }
  return -1;
}

void unwatch_mapping(int slot) noexcept {
  if (slot < 0 || slot >= kSlots) return;
  g_slots[slot].begin.store(0, std::memory_order_release);
}

bool mapping_faulted(int slot) noexcept {
  return slot >= 0 && slot < kSlots && g_slots[slot].faulted.load(std::memory_order_acquire);
}

}  // namespace gravifix
