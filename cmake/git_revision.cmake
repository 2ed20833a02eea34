# Writes OUT (a header with the version and the git revision of SOURCE_DIR) at every build, but
# touches it only when the text changes, so a commit re-links nothing else. Outside a git clone
# (a source tarball) the revision is "unknown".
execute_process(COMMAND git describe --always --dirty --abbrev=12 --match=no-tag-matches-this
                WORKING_DIRECTORY "${SOURCE_DIR}" OUTPUT_VARIABLE rev OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE failed ERROR_QUIET)
if(failed OR rev STREQUAL "")
  set(rev "unknown")
endif()
file(WRITE "${OUT}.new" "#pragma once\n#define GRAVIFIX_VERSION \"${VERSION}\"\ninline constexpr const char* kGitRevision = \"${rev}\";\n")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different "${OUT}.new" "${OUT}")
file(REMOVE "${OUT}.new")
