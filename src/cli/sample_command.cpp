// `gravifix sample [--faces N] [--clean] OUT.ply`: the built-in scan-like sherd (sample/scan_sample),
// with its defects unless --clean, for trying the tool without a scan.
#include <iostream>
#include <stdexcept>

#include "args.hpp"
#include "commands.hpp"
#include "sample/scan_sample.hpp"
#include "stream/ply_writer.hpp"

namespace gravifix::cli {

int sample_command(const std::vector<std::string>& args) {
  ScanSampleOptions opt;
  const std::string out =
      Args("sample")
          .value("--faces",
                 [&](const std::string& text, const std::string& option) {
                   const bool defects = opt.defects;  // --clean may come first
                   opt = scan_sample_options_for_faces(parse_count(text, option, 1, uint64_t(1) << 31));
                   opt.defects = defects;
                 })
          .flag("--clean", opt.defects, false)
          .parse_one(args, "sample: one output file at a time");
  if (out.empty()) throw std::invalid_argument("sample: give the output file name");
  IndexedMesh m = make_scan_sample(opt);
  WriteOptions wo;
  wo.comments.push_back("gravifix built-in scan-like sample (synthetic terracotta sherd)");
  write_ply(out, m, wo);
  std::cout << "wrote " << out << ": " << m.vertex_count() << " vertices, " << m.face_count() << " faces\n";
  return kOk;
}

}  // namespace gravifix::cli
