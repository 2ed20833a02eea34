# Writes OUT, a help2man include file with one section per command, each the text of
# `GRAVIFIX help COMMAND`, so the man page carries every command's options from the binary itself.
set(text "[COMMANDS]\n")
foreach(cmd diagnose clean simplify run batch merge report compare sample)
  execute_process(COMMAND ${GRAVIFIX} help ${cmd} OUTPUT_VARIABLE help RESULT_VARIABLE failed)
  if(failed)
    message(FATAL_ERROR "`${GRAVIFIX} help ${cmd}` failed")
  endif()
  # roff: a backslash is written \e; a line starting with . or ' would be a request.
  string(REPLACE "\\" "\\e" help "${help}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" help "${help}")
  string(APPEND text ".SS ${cmd}\n.nf\n${help}.fi\n")
endforeach()
file(WRITE "${OUT}" "${text}")
