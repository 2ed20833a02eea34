#pragma once
/// \file gravifix/version.hpp
#include <string>

namespace gravifix::api {

/// The library's version ("0.1.0") and the git revision it was built from ("unknown" outside git).
std::string version();
std::string git_revision();

}  // namespace gravifix::api
