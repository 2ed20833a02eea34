// Streams a scan-like PLY of any size straight to disk for the scale benchmarks: the streamed
// sherd of src/sample/streamed_sherd.hpp (its shape, holes and defects are described there).
//
// Usage: gen_scan OUT.ply --faces N [--defects] [--seed S]
// Exit codes: 0 written, 1 bad arguments, 2 cannot write, 3 internal error.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include "sample/streamed_sherd.hpp"
#include "core/errors.hpp"

namespace {

[[noreturn]] void usage(const std::string& why) {
  throw std::invalid_argument(why + "\nusage: gen_scan OUT.ply --faces N [--defects] [--seed S]");
}

uint64_t parse_count(const std::string& flag, const char* text) {
  const std::string s = text;
  if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos) usage(flag + " takes a whole number");
  try {
    return std::stoull(s);
  } catch (const std::exception&) {
    usage(flag + " " + s + " is out of range");
  }
}

int run(int argc, char** argv) {
  using namespace gravifix::sample;
  std::string out_path;
  StreamedSherdOptions options;
  options.faces = 0;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--help" || arg == "-h") {
      std::printf("usage: gen_scan OUT.ply --faces N [--defects] [--seed S]\n");
      return 0;
    }
    if (arg == "--defects") {
      options.defects = true;
    } else if (arg == "--faces" || arg == "--seed") {
      if (a + 1 >= argc) usage(arg + " needs a value");
      (arg == "--faces" ? options.faces : options.seed) = parse_count(arg, argv[++a]);
    } else if (!arg.empty() && arg[0] == '-') {
      usage("unknown option " + arg);
    } else if (out_path.empty()) {
      out_path = arg;
    } else {
      usage("one output file only");
    }
  }
  if (out_path.empty()) usage("no output file");
  if (options.faces < kStreamedSherdMinFaces || options.faces > kStreamedSherdMaxFaces)
    usage("--faces must be from " + std::to_string(kStreamedSherdMinFaces) + " to " +
          std::to_string(kStreamedSherdMaxFaces));

  const auto t0 = std::chrono::steady_clock::now();
  const StreamedSherdSummary s = write_streamed_sherd(out_path, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %llu vertices, %llu faces, %.1f MB in %.2f s (%.1f M faces/s)\n", out_path.c_str(),
              static_cast<unsigned long long>(s.vertices), static_cast<unsigned long long>(s.faces),
              static_cast<double>(s.bytes) / 1e6, seconds, static_cast<double>(s.faces) / seconds / 1e6);
  std::printf("grid: %u rings x %u vertices (faces %u up, rim and break %u), cells %.4f x %.4f mm\n", s.rings,
              s.ring_vertices, s.face_quads, s.wall_quads, s.cell_across, s.cell_up);
  std::printf("native holes: %zu (%llu quads cut, %llu vertices not written)\n", s.holes,
              static_cast<unsigned long long>(s.cut_quads), static_cast<unsigned long long>(s.removed_vertices));
  for (const auto& [what, count] : s.defects) std::printf("defects: %u %s\n", count, what.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "gen_scan: %s\n", e.what());
    return 1;
  } catch (const gravifix::InputError& e) {
    std::fprintf(stderr, "gen_scan: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gen_scan: internal error: %s\n", e.what());
    return 3;
  }
}
