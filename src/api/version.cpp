#include "git_revision.hpp"  // generated at build time (cmake/git_revision.cmake)
#include "gravifix/version.hpp"

namespace gravifix::api {

std::string version() { return GRAVIFIX_VERSION; }
std::string git_revision() { return kGitRevision; }

}  // namespace gravifix::api
