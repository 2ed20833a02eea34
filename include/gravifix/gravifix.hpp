#pragma once
/// \file gravifix/gravifix.hpp
/// The public gravifix C++ API, everything in namespace gravifix::api:
///   read_ply / write_ply (io.hpp), diagnose (diagnose.hpp), clean (clean.hpp),
///   simplify to nested levels (simplify.hpp), the whole run on a file (run.hpp), compare
///   (compare.hpp), the errors they throw (errors.hpp) and the progress callback (progress.hpp).
/// Link the CMake target gravifix::gravifix (find_package(gravifix CONFIG REQUIRED)).
/// Library calls never print and never exit (progress and log lines go to the callback), and run
/// their work on TBB's threads. Functions that take a Mesh by value: pass it with std::move when
/// you no longer need it, and its arrays are used in place instead of copied.
#include "clean.hpp"
#include "compare.hpp"
#include "diagnose.hpp"
#include "errors.hpp"
#include "io.hpp"
#include "mesh.hpp"
#include "progress.hpp"
#include "run.hpp"
#include "simplify.hpp"
#include "version.hpp"
