// Reads a scan, cleans it, simplifies it to two levels and writes them: IN.ply OUT_DIR
#include <gravifix/gravifix.hpp>

#include <iostream>

int main(int argc, char** argv) {
  if (argc != 3) return std::cerr << "usage: clean_and_simplify IN.ply OUT_DIR\n", 1;
  namespace gfx = gravifix::api;
  try {
    gfx::CleanResult c = gfx::clean(gfx::read_ply(argv[1]));
    std::cout << "clean: " << c.status << "\n";
    for (const gfx::Level& l : gfx::simplify(c.mesh, {.targets = {20000, 5000}})) {
      gfx::write_ply(std::string(argv[2]) + "/level_" + l.name + ".ply", l.mesh, &l.orig_index);
      std::cout << l.name << ": " << l.mesh.face_count() << " faces, max error " << l.max_error_percent << " %\n";
    }
    return c.success ? 0 : 4;
  } catch (const std::exception& e) {
    return std::cerr << "error: " << e.what() << "\n", 2;
  }
}
