# cmake -DPDFLATEX=... -DTEXINPUTS=... -DTEX=<main.tex> -P run_pdflatex.cmake
# One pdflatex pass in the current directory. pdflatex's chatter is kept out of the build log;
# on failure the errors (file:line: lines and '!' lines) and the log's tail are printed.
set(ENV{TEXINPUTS} "${TEXINPUTS}")
set(ENV{max_print_line} 1000)  # unwrapped lines, so errors are matched whole
execute_process(
  COMMAND ${PDFLATEX} -interaction=nonstopmode -halt-on-error -file-line-error ${TEX}
  OUTPUT_VARIABLE out ERROR_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  string(REPLACE "\n" ";" lines "${out}")
  set(errors "")
  foreach(line IN LISTS lines)
    if(line MATCHES "^!|:[0-9]+: ")
      string(APPEND errors "  ${line}\n")
    endif()
  endforeach()
  string(LENGTH "${out}" n)
  if(n GREATER 3000)
    math(EXPR start "${n} - 3000")
    string(SUBSTRING "${out}" ${start} -1 out)
  endif()
  message(FATAL_ERROR "pdflatex failed on ${TEX} (exit ${rc}).\nErrors:\n${errors}\nEnd of output:\n${out}")
endif()
# Unresolved numbers and figures are expected before the studies have run; say so once.
string(REGEX MATCHALL "cwm Warning: [^\n]*" notes "${out}")
list(LENGTH notes n_notes)
if(n_notes GREATER 0)
  message(STATUS "paper: ${n_notes} cwm note(s) about results not yet generated (see cwm.log)")
endif()
